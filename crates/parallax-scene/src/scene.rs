//! A scene in memory: the pair, its calibration and whatever ground truth it has, and the
//! names of its files in the scene directory layout ([`crate::load_scene`] and
//! [`crate::write_scene`] read and write them).

use std::path::PathBuf;

use parallax_image::{GrayImage, Image};

use crate::camera::SceneCalib;
use crate::field::{HeightGrid, Rock};

pub const LEFT_FILE: &str = "im0.png";
pub const RIGHT_FILE: &str = "im1.png";
pub const DISPARITY_FILE: &str = "disp0GT.pfm";
pub const CALIB_FILE: &str = "calib.txt";
pub const ROCKS_FILE: &str = "rocks.json";
pub const HEIGHT_FILE: &str = "heightGT.pfm";
pub const HEIGHT_META_FILE: &str = "heightGT.json";

/// A stereo scene: the pair, its calibration and whatever ground truth it has.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    /// The directory it was loaded from, if any.
    pub dir: Option<PathBuf>,
    pub left: GrayImage,
    pub right: GrayImage,
    /// Exact disparity of the left view's pixel centres (inf = sky / none).
    pub disparity_gt: Option<Image<f32>>,
    pub calib: SceneCalib,
    pub rocks: Option<Vec<Rock>>,
    pub height_gt: Option<HeightGrid>,
}

impl Scene {
    /// One sentence per score this scene cannot support, naming the missing file.
    pub fn unavailable_scores(&self) -> Vec<String> {
        let dir = self
            .dir
            .as_ref()
            .map(|d| d.display().to_string())
            .unwrap_or_else(|| self.name.clone());
        let mut out = Vec::new();
        if self.disparity_gt.is_none() {
            out.push(format!("{dir}: no {DISPARITY_FILE}, so disparity error and the GT-disparity reference map are unavailable"));
        }
        if self.rocks.is_none() {
            out.push(format!(
                "{dir}: no {ROCKS_FILE}, so obstacle recall is unavailable"
            ));
        }
        if self.height_gt.is_none() {
            out.push(format!(
                "{dir}: no {HEIGHT_FILE} + {HEIGHT_META_FILE}, so the true terrain map (false alarms) is unavailable"
            ));
        }
        if self.calib.camera_height_m.is_none() || self.calib.tilt_deg.is_none() {
            out.push(format!("{dir}: {CALIB_FILE} has no camera_height_m / tilt_deg, so the ground pose must be estimated"));
        }
        out
    }
}
