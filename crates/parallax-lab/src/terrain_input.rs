//! The camera-frame cloud the terrain mapper starts from when it is given a pair rather than
//! a PLY cloud: reprojected from a given disparity map of the left image (e.g. a dataset's
//! ground truth), or matched by the stereo engine.

use std::path::Path;

use parallax_image::{gray_to_rgb, load_rgb, read_disparity, RgbImage};
use parallax_matcher::Algorithm;
use parallax_stereo::{
    disparity_to_points_camera, EngineConfig, RectifiedGeometry, StereoCalibration, StereoEngine,
    StereoPair,
};

use crate::LabError;

/// A cloud in the left camera's optical frame with the image it was seen in (for overlays).
pub struct CameraCloud {
    pub points: Vec<[f32; 3]>,
    pub image: RgbImage,
    /// rectify + disparity + point cloud, ms (`None` for a given disparity map).
    pub stereo_ms: Option<f64>,
    /// The rectified pair's geometry (focal length, baseline: the stereo error model).
    pub geometry: RectifiedGeometry,
}

/// Reprojects the disparity map in `disparity` (PFM or 16-bit KITTI PNG) of the rectified
/// left image `left` with `calib`'s geometry; `calib_name` names the calibration in errors.
pub fn camera_cloud_from_disparity(
    left: &Path,
    disparity: &Path,
    calib: &StereoCalibration,
    calib_name: &str,
) -> Result<CameraCloud, LabError> {
    let d = read_disparity(disparity)?;
    let geometry = calib.geometry().ok_or_else(|| LabError::Input {
        what: format!("{calib_name}: the calibration gives no rectified geometry"),
    })?;
    let image = load_rgb(left)?;
    if (image.width, image.height) != (d.width(), d.height()) {
        return Err(LabError::Input {
            what: format!(
                "{}: disparity is {}x{} but the left image {} is {}x{}",
                disparity.display(),
                d.width(),
                d.height(),
                left.display(),
                image.width,
                image.height
            ),
        });
    }
    let cloud = disparity_to_points_camera(&d, &geometry, None)?;
    Ok(CameraCloud {
        points: cloud.points,
        image,
        stereo_ms: None,
        geometry,
    })
}

/// Matches `pair` with the engine (its cloud in the camera frame) and times the stages.
pub fn camera_cloud_from_pair(
    pair: &StereoPair,
    config: EngineConfig,
) -> Result<CameraCloud, LabError> {
    let mut engine = StereoEngine::new(EngineConfig {
        cloud: true,
        ground: None,
        ..config
    })?;
    let frame = engine.process(pair)?;
    let stereo_ms = frame.timings.iter().map(|t| t.wall_ms()).sum();
    let no_geometry = || LabError::Input {
        what: "no point cloud was produced (the calibration has no rectified geometry)".into(),
    };
    let cloud = frame.cloud.ok_or_else(no_geometry)?;
    let geometry = frame.geometry.ok_or_else(no_geometry)?;
    Ok(CameraCloud {
        points: cloud.points,
        image: gray_to_rgb(&frame.rectified.left),
        stereo_ms: Some(stereo_ms),
        geometry,
    })
}

/// Below this share of its pixels matched, a pair is worth matching the other way round
/// (a correctly ordered pair of real ground matches 50-100 % with SGM; the MYNT EYE pair
/// swapped matches 8 %).
pub const SPARSE_MATCH_FRACTION: f64 = 0.25;
/// The other order must match at least this many times more pixels to call a pair swapped.
pub const SWAPPED_MATCH_RATIO: f64 = 2.0;
/// ... and at least this share of the pixels: a blank or dark pair that matches almost
/// nothing either way is not called swapped.
pub const SWAPPED_MATCH_FRACTION: f64 = 0.125;

/// Points matched with the pair as given and with its images swapped, of `pixels`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwapCheck {
    pub points_as_given: usize,
    pub points_swapped: usize,
    pub pixels: usize,
}

impl SwapCheck {
    /// Whether the swapped order matches [`SWAPPED_MATCH_RATIO`] times more, and at least
    /// [`SWAPPED_MATCH_FRACTION`] of the pixels.
    pub fn looks_swapped(&self) -> bool {
        let swapped = self.points_swapped as f64;
        swapped >= SWAPPED_MATCH_RATIO * self.points_as_given.max(1) as f64
            && swapped >= SWAPPED_MATCH_FRACTION * self.pixels as f64
    }
}

/// The points of an organised cloud that were matched (finite; the others are NaN).
fn matched_points(points: &[[f32; 3]]) -> usize {
    points.iter().filter(|p| p[2].is_finite()).count()
}

/// A pair whose semi-global organised cloud `as_given` has matched points covering under
/// [`SPARSE_MATCH_FRACTION`] of its pixels is matched once more with its left and right
/// images exchanged (same calibration and settings); `None` when the cloud is dense enough
/// not to ask, or for block matching (sparse by design on weak texture). A swapped
/// pair's true disparities are negative, outside the matcher's range, so it matches
/// little as given and much the other way round; a pair that is merely hard to match
/// (texture, exposure) matches little both ways.
pub fn check_swapped(
    pair: &StereoPair,
    config: EngineConfig,
    as_given: &[[f32; 3]],
) -> Result<Option<SwapCheck>, LabError> {
    if config.matcher.algorithm != Algorithm::Sgm {
        return Ok(None);
    }
    let points_as_given = matched_points(as_given);
    let pixels = pair.left.width() * pair.left.height();
    if points_as_given as f64 >= SPARSE_MATCH_FRACTION * pixels as f64 {
        return Ok(None);
    }
    let swapped = StereoPair {
        name: pair.name.clone(),
        left: pair.right.clone(),
        right: pair.left.clone(),
        calibration: pair.calibration.clone(),
        left_path: pair.right_path.clone(),
        right_path: pair.left_path.clone(),
    };
    let cloud = camera_cloud_from_pair(&swapped, config)?;
    Ok(Some(SwapCheck {
        points_as_given,
        points_swapped: matched_points(&cloud.points),
        pixels,
    }))
}

#[cfg(test)]
mod swap_tests {
    use super::SwapCheck;

    #[test]
    fn a_swap_needs_twice_the_points_the_other_way_round() {
        // the MYNT EYE pair swapped: 19 840 points as given, 189 250 the other way round
        let c = |a, b| SwapCheck {
            points_as_given: a,
            points_swapped: b,
            pixels: 360_960,
        };
        assert!(c(30_000, 200_000).looks_swapped());
        assert!(c(30_000, 60_000).looks_swapped());
        assert!(!c(30_000, 59_999).looks_swapped());
        assert!(!c(30_000, 20_000).looks_swapped());
        // a blank pair: next to nothing either way
        assert!(!c(0, 5).looks_swapped() && !c(100, 40_000).looks_swapped());
        assert!(c(100, 45_120).looks_swapped());
    }
}
