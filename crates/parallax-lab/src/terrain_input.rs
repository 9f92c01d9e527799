//! The camera-frame cloud the terrain mapper starts from when it is given a pair rather than
//! a PLY cloud: reprojected from a given disparity map of the left image (e.g. a dataset's
//! ground truth), or matched by the stereo engine.

use std::path::Path;

use parallax_image::{gray_to_rgb, load_rgb, read_disparity, RgbImage};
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
