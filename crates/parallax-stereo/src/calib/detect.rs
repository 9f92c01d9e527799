//! Format auto-detection: [`load_calibration`] looks at the content, not the file name.

use std::path::{Path, PathBuf};

use super::file::read;
use super::model::StereoCalibration;
use super::{kitti, middlebury, opencv, ros, toml_format, yaml};
use crate::error::CalibError;

fn looks_like_yaml(text: &str) -> bool {
    text.trim_start().starts_with("%YAML")
        || text.contains("!!opencv-matrix")
        || text.contains("camera_matrix:")
}

/// Loads a stereo calibration from one file (OpenCV stereo YAML, Middlebury/ETH3D
/// `calib.txt`, KITTI `P0..P3` or `calib_cam_to_cam.txt` — grey cameras 0/1 —, Parallax
/// TOML) or two files (ROS `camera_info` YAML, left then right). The format is detected
/// from the content; errors name the file and the missing key or bad value.
pub fn load_calibration(paths: &[PathBuf]) -> Result<StereoCalibration, CalibError> {
    load_calibration_with_cameras(paths, None)
}

/// [`load_calibration`] with a camera choice for KITTI files (`P0..P3` and
/// `calib_cam_to_cam.txt` hold four cameras: 0/1 grey, 2/3 colour): `cameras` =
/// `(left, right)`, each 0..=3, or `None` for the grey pair. A choice given for any other
/// format is an error (it would be silently meaningless).
pub fn load_calibration_with_cameras(
    paths: &[PathBuf],
    cameras: Option<(u8, u8)>,
) -> Result<StereoCalibration, CalibError> {
    if let (Some((l, r)), Some(first)) = (cameras, paths.first()) {
        if l > 3 || r > 3 || l == r {
            return Err(CalibError::invalid(
                first,
                format!("cameras {l},{r}: KITTI has cameras 0-3 (0/1 grey, 2/3 colour); give two different ones"),
            ));
        }
    }
    match paths {
        [one] => load_one(one, cameras),
        [left, right] => match cameras {
            Some((l, r)) => Err(CalibError::invalid(
                left,
                format!("--cameras {l},{r} chooses cameras of one KITTI calibration file, not of a camera_info pair"),
            )),
            None => load_ros_pair(left, right),
        },
        [] => Err(CalibError::invalid(
            Path::new("<none>"),
            "no calibration file given",
        )),
        [first, ..] => Err(CalibError::invalid(
            first,
            format!(
                "{} calibration files given; expected one stereo file or two camera_info files",
                paths.len()
            ),
        )),
    }
}

fn load_one(path: &Path, cameras: Option<(u8, u8)>) -> Result<StereoCalibration, CalibError> {
    let text = read(path)?;
    let (l, r) = cameras.unwrap_or_else(kitti::default_pair);
    if kitti::looks_like_cam_to_cam(&text) {
        return kitti::cam_to_cam(path, &text, l, r);
    }
    if kitti::looks_like_projections(&text) {
        return kitti::projections(path, &text, l, r);
    }
    if let Some((l, r)) = cameras {
        return Err(CalibError::invalid(
            path,
            format!("--cameras {l},{r} chooses cameras of a KITTI calibration file, and this is not one"),
        ));
    }
    if middlebury::looks_like(&text) {
        return middlebury::parse(path, &text);
    }
    if toml_format::looks_like(&text) {
        return toml_format::parse(path, &text);
    }
    if looks_like_yaml(&text) || path.extension().is_some_and(|e| e == "yml" || e == "yaml") {
        let doc = yaml::parse(path, &text)?;
        if ros::looks_like(&doc) {
            return Err(CalibError::invalid(
                path,
                "a ROS camera_info file describes one camera: give the left and the right camera's files together (LEFT.yaml,RIGHT.yaml)",
            ));
        }
        return opencv::from_yaml(path, &doc);
    }
    if text.trim_start().starts_with("<?xml") || text.contains("<opencv_storage>") {
        return Err(CalibError::UnknownFormat {
            path: path.to_path_buf(),
            hint: "OpenCV XML storage is not read; convert it to YAML (cv2.FileStorage can)".into(),
        });
    }
    Err(CalibError::UnknownFormat {
        path: path.to_path_buf(),
        hint: "expected OpenCV YAML, ROS camera_info, Middlebury calib.txt, KITTI calib or Parallax TOML".into(),
    })
}

fn load_ros_pair(left: &Path, right: &Path) -> Result<StereoCalibration, CalibError> {
    let mut docs = Vec::with_capacity(2);
    for path in [left, right] {
        let text = read(path)?;
        let doc = yaml::parse(path, &text)?;
        if !ros::looks_like(&doc) {
            return Err(CalibError::invalid(
                path,
                "two calibration files must both be ROS camera_info YAML (camera_matrix, projection_matrix)",
            ));
        }
        docs.push(doc);
    }
    ros::from_pair([left, right], [&docs[0], &docs[1]])
}
