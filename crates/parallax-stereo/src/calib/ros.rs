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

struct RosCamera {
    size: ImageSize,
    intrinsics: CameraIntrinsics,
    r: Matrix3<f64>,
    p: Matrix3x4<f64>,
}

fn camera(path: &Path, doc: &Yaml) -> Result<RosCamera, CalibError> {
    let size = image_size_from_numbers(
        path,
        "image_width/image_height",
        number(path, doc, "image_width")?,
        number(path, doc, "image_height")?,
    )?;
    let k: Matrix3<f64> = fixed(
        path,
        "camera_matrix",
        &matrix(path, doc, "camera_matrix")?.2,
    )?;
    check_camera_matrix(path, "camera_matrix", &k)?;
    let model_name = doc["distortion_model"]
        .as_str()
        .ok_or_else(|| CalibError::missing(path, "distortion_model"))?;
    let model = DistortionModel::from_name(model_name).ok_or_else(|| {
        CalibError::bad(
            path,
            "distortion_model",
            format!("`{model_name}` is not plumb_bob, rational_polynomial or equidistant"),
        )
    })?;
    let coeffs = matrix(path, doc, "distortion_coefficients")?.2;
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
    let r: Matrix3<f64> = fixed(
        path,
        "rectification_matrix",
        &matrix(path, doc, "rectification_matrix")?.2,
    )?;
    let p: Matrix3x4<f64> = fixed(
        path,
        "projection_matrix",
        &matrix(path, doc, "projection_matrix")?.2,
    )?;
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
    let left = camera(paths[0], docs[0])?;
    let right = camera(paths[1], docs[1])?;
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
    let identity_r = left.r == Matrix3::identity() && right.r == Matrix3::identity();
    let rectified = identity_r
        && left.intrinsics.distortion.is_none()
        && right.intrinsics.distortion.is_none()
        && left.p.fixed_view::<3, 3>(0, 0) == left.intrinsics.k
        && right.p.fixed_view::<3, 3>(0, 0) == right.intrinsics.k;
    let source = format!("{},{}", paths[0].display(), paths[1].display());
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
