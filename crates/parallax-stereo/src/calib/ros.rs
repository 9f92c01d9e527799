//! ROS `camera_info` YAML (one file per camera, as written by `camera_calibration`):
//! `image_width`, `image_height`, `camera_matrix`, `distortion_model`,
//! `distortion_coefficients`, `rectification_matrix`, `projection_matrix`.
//! The pair's rectification is the files' R and P; the baseline is `-P_right[0,3] / fx`.

use std::path::Path;

use nalgebra::{Matrix3, Matrix3x4};
use yaml_rust2::Yaml;

use super::model::{
    check_camera_matrix, image_size_from_numbers, CalibFormat, CameraIntrinsics, Distortion,
    DistortionModel, ImageSize, Rectification, StereoCalibration,
};
use super::yaml::{fixed, matrix, number};
use crate::error::CalibError;

/// True when the document looks like a ROS `camera_info`.
pub(crate) fn looks_like(doc: &Yaml) -> bool {
    !doc["camera_matrix"].is_badvalue() && !doc["projection_matrix"].is_badvalue()
}

/// One camera's `camera_info` as numbers, whether it came from a YAML file or a
/// `sensor_msgs/CameraInfo` message: the image size, K, the distortion model and its
/// coefficients, R and P (row-major, as ROS stores them).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfoNumbers {
    pub width: f64,
    pub height: f64,
    pub k: Vec<f64>,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub r: Vec<f64>,
    pub p: Vec<f64>,
}

struct RosCamera {
    size: ImageSize,
    intrinsics: CameraIntrinsics,
    r: Matrix3<f64>,
    p: Matrix3x4<f64>,
}

fn numbers_from_yaml(path: &Path, doc: &Yaml) -> Result<CameraInfoNumbers, CalibError> {
    Ok(CameraInfoNumbers {
        width: number(path, doc, "image_width")?,
        height: number(path, doc, "image_height")?,
        k: matrix(path, doc, "camera_matrix")?.2,
        distortion_model: doc["distortion_model"]
            .as_str()
            .ok_or_else(|| CalibError::missing(path, "distortion_model"))?
            .to_string(),
        d: matrix(path, doc, "distortion_coefficients")?.2,
        r: matrix(path, doc, "rectification_matrix")?.2,
        p: matrix(path, doc, "projection_matrix")?.2,
    })
}

/// Checks one camera's numbers; `path` names where they came from in the errors (a file, or
/// a bag and topic), and the keys are the YAML file's.
fn camera(path: &Path, info: &CameraInfoNumbers) -> Result<RosCamera, CalibError> {
    let size = image_size_from_numbers(path, "image_width/image_height", info.width, info.height)?;
    let k: Matrix3<f64> = fixed(path, "camera_matrix", &info.k)?;
    check_camera_matrix(path, "camera_matrix", &k)?;
    let model_name = info.distortion_model.as_str();
    let model = DistortionModel::from_name(model_name).ok_or_else(|| {
        CalibError::bad(
            path,
            "distortion_model",
            format!("`{model_name}` is not plumb_bob, rational_polynomial or equidistant"),
        )
    })?;
    let coeffs = info.d.clone();
    let expected = match model {
        DistortionModel::None => 0..=usize::MAX,
        DistortionModel::PlumbBob => 4..=5,
        DistortionModel::RationalPolynomial => 8..=14,
        DistortionModel::Equidistant => 4..=4,
    };
    if !expected.contains(&coeffs.len()) {
        return Err(CalibError::bad(
            path,
            "distortion_coefficients",
            format!(
                "{} coefficients do not fit model {model_name}",
                coeffs.len()
            ),
        ));
    }
    let r: Matrix3<f64> = fixed(path, "rectification_matrix", &info.r)?;
    let p: Matrix3x4<f64> = fixed(path, "projection_matrix", &info.p)?;
    if !(p[(0, 0)] > 0.0 && p[(1, 1)] > 0.0) {
        return Err(CalibError::Singular {
            path: path.to_path_buf(),
            key: "projection_matrix".into(),
            message: "focal lengths must be positive".into(),
        });
    }
    Ok(RosCamera {
        size,
        intrinsics: CameraIntrinsics {
            k,
            distortion: Distortion { model, coeffs },
        },
        r,
        p,
    })
}

/// Combines the left and right `camera_info` documents.
pub(crate) fn from_pair(
    paths: [&Path; 2],
    docs: [&Yaml; 2],
) -> Result<StereoCalibration, CalibError> {
    let left = numbers_from_yaml(paths[0], docs[0])?;
    let right = numbers_from_yaml(paths[1], docs[1])?;
    calibration_from_camera_info(paths, [&left, &right], false)
}

/// The pair's calibration from the left and right `camera_info` (files or messages; `paths`
/// name them in errors): rectification by their R and P, baseline `-P_right[0,3] / fx`.
/// With `rectified_only` the images are taken as already rectified and only P is used
/// (K = P's left 3x3, no distortion), as for `image_rect` topics.
pub fn calibration_from_camera_info(
    paths: [&Path; 2],
    infos: [&CameraInfoNumbers; 2],
    rectified_only: bool,
) -> Result<StereoCalibration, CalibError> {
    let left = camera(paths[0], infos[0])?;
    let right = camera(paths[1], infos[1])?;
    if left.size != right.size {
        return Err(CalibError::invalid(
            paths[1],
            format!(
                "image size {}x{} differs from {} ({}x{})",
                right.size.width,
                right.size.height,
                paths[0].display(),
                left.size.width,
                left.size.height
            ),
        ));
    }
    let f = right.p[(0, 0)];
    let baseline_m = (left.p[(0, 3)] - right.p[(0, 3)]) / f;
    let source = format!("{},{}", paths[0].display(), paths[1].display());
    if rectified_only {
        let k_left: Matrix3<f64> = left.p.fixed_view::<3, 3>(0, 0).into_owned();
        let k_right: Matrix3<f64> = right.p.fixed_view::<3, 3>(0, 0).into_owned();
        check_camera_matrix(paths[0], "projection_matrix", &k_left)?;
        check_camera_matrix(paths[1], "projection_matrix", &k_right)?;
        let calib = StereoCalibration::rectified_pinhole_pair(
            k_left,
            k_right,
            baseline_m,
            Some(left.size),
            source,
            CalibFormat::RosCameraInfo,
            vec!["rectified images: only P is used".into()],
        );
        calib.validate(paths[1])?;
        return Ok(calib);
    }
    let identity_r = left.r == Matrix3::identity() && right.r == Matrix3::identity();
    let rectified = identity_r
        && left.intrinsics.distortion.is_none()
        && right.intrinsics.distortion.is_none()
        && left.p.fixed_view::<3, 3>(0, 0) == left.intrinsics.k
        && right.p.fixed_view::<3, 3>(0, 0) == right.intrinsics.k;
    let calib = StereoCalibration {
        image_size: Some(left.size),
        left: left.intrinsics,
        right: right.intrinsics,
        extrinsics: None,
        rectification: Some(Rectification {
            r_left: left.r,
            r_right: right.r,
            p_left: left.p,
            p_right: right.p,
            size: Some(left.size),
        }),
        rectified,
        baseline_m,
        source,
        format: CalibFormat::RosCameraInfo,
        notes: Vec::new(),
    };
    calib.validate(paths[1])?;
    Ok(calib)
}

fn ros_matrix(out: &mut String, key: &str, rows: usize, cols: usize, data: &[f64]) {
    let values: Vec<String> = data.iter().map(|v| format!("{v:.17e}")).collect();
    out.push_str(&format!(
        "{key}:\n  rows: {rows}\n  cols: {cols}\n  data: [{}]\n",
        values.join(", ")
    ));
}

/// Writes a raw rig as the two ROS `camera_info` YAML files (left, right) that
/// `camera_calibration` writes: K, distortion, and the Bouguet rectification R and P of
/// OpenCV's default scaling (alpha −1). Read back by [`crate::load_calibration`] given
/// both files.
pub fn calibration_to_ros_yaml(
    calib: &StereoCalibration,
    camera_names: [&str; 2],
) -> Result<[String; 2], CalibError> {
    let path = Path::new(&calib.source);
    let size = calib
        .image_size
        .ok_or_else(|| CalibError::invalid(path, "image size unknown; cannot write camera_info"))?;
    let rect = crate::rectify::stereo_rectify(calib, crate::rectify::ALPHA_DEFAULT)
        .map_err(|e| CalibError::invalid(path, e.to_string()))?;
    let r = &rect.rectification;
    let row_major = |m: &[f64], rows: usize, cols: usize| -> Vec<f64> {
        // nalgebra stores column-major
        (0..rows)
            .flat_map(|i| (0..cols).map(move |j| m[j * rows + i]))
            .collect()
    };
    let mut files = [String::new(), String::new()];
    for (k, (cam, rr, p, name)) in [
        (&calib.left, &r.r_left, &r.p_left, camera_names[0]),
        (&calib.right, &r.r_right, &r.p_right, camera_names[1]),
    ]
    .into_iter()
    .enumerate()
    {
        let out = &mut files[k];
        out.push_str(&format!(
            "image_width: {}\nimage_height: {}\ncamera_name: {name}\n",
            size.width, size.height
        ));
        ros_matrix(
            out,
            "camera_matrix",
            3,
            3,
            &row_major(cam.k.as_slice(), 3, 3),
        );
        let model = match cam.distortion.model {
            DistortionModel::None => DistortionModel::PlumbBob,
            m => m,
        };
        out.push_str(&format!("distortion_model: {}\n", model.ros_name()));
        let mut d = cam.distortion.coeffs.clone();
        if d.is_empty() {
            d = vec![0.0; 5];
        }
        ros_matrix(out, "distortion_coefficients", 1, d.len(), &d);
        ros_matrix(
            out,
            "rectification_matrix",
            3,
            3,
            &row_major(rr.as_slice(), 3, 3),
        );
        ros_matrix(
            out,
            "projection_matrix",
            3,
            4,
            &row_major(p.as_slice(), 3, 4),
        );
    }
    Ok(files)
}
