//! Parallax's own calibration file (TOML), read and written:
//!
//! ```toml
//! width = 752
//! height = 480
//! rectified = false
//! [left]
//! k = [fx, 0, cx, 0, fy, cy, 0, 0, 1]   # row-major
//! distortion_model = "plumb_bob"        # none | plumb_bob | rational_polynomial | equidistant
//! distortion = [k1, k2, p1, p2, k3]
//! [right]
//! # same keys
//! [extrinsics]                           # right-from-left: x_r = R x_l + T
//! rotation = [ … 9 … ]
//! translation_m = [tx, ty, tz]
//! [rectification]                        # optional: R1/R2/P1/P2
//! r_left = [ … 9 … ]
//! r_right = [ … 9 … ]
//! p_left = [ … 12 … ]
//! p_right = [ … 12 … ]
//! ```
//! An already rectified pair may omit `extrinsics` and give `baseline_m` instead.

use std::path::Path;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use super::model::{
    check_camera_matrix, CalibFormat, CameraIntrinsics, Distortion, DistortionModel, Extrinsics,
    ImageSize, Rectification, StereoCalibration,
};
use crate::error::CalibError;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlCamera {
    k: Vec<f64>,
    distortion_model: DistortionModel,
    #[serde(default)]
    distortion: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlExtrinsics {
    rotation: Vec<f64>,
    translation_m: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlRectification {
    r_left: Vec<f64>,
    r_right: Vec<f64>,
    p_left: Vec<f64>,
    p_right: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlCalibration {
    width: usize,
    height: usize,
    #[serde(default)]
    rectified: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    baseline_m: Option<f64>,
    left: TomlCamera,
    right: TomlCamera,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    extrinsics: Option<TomlExtrinsics>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rectification: Option<TomlRectification>,
}

/// True when the text looks like Parallax TOML.
pub(crate) fn looks_like(text: &str) -> bool {
    text.lines().any(|l| l.trim() == "[left]")
}

fn mat<const R: usize, const C: usize>(
    path: &Path,
    key: &str,
    v: &[f64],
) -> Result<nalgebra::SMatrix<f64, R, C>, CalibError> {
    super::yaml::fixed::<R, C>(path, key, v)
}

fn camera(path: &Path, side: &str, c: &TomlCamera) -> Result<CameraIntrinsics, CalibError> {
    let key = format!("{side}.k");
    let k: Matrix3<f64> = mat(path, &key, &c.k)?;
    check_camera_matrix(path, &key, &k)?;
    Ok(CameraIntrinsics {
        k,
        distortion: Distortion {
            model: c.distortion_model,
            coeffs: c.distortion.clone(),
        },
    })
}

pub(crate) fn parse(path: &Path, text: &str) -> Result<StereoCalibration, CalibError> {
    let t: TomlCalibration = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].lines().count().max(1))
            .unwrap_or(0);
        CalibError::Syntax {
            path: path.to_path_buf(),
            line,
            message: e.message().to_string(),
        }
    })?;
    let left = camera(path, "left", &t.left)?;
    let right = camera(path, "right", &t.right)?;
    let extrinsics = match &t.extrinsics {
        Some(e) => Some(Extrinsics {
            rotation: mat(path, "extrinsics.rotation", &e.rotation)?,
            translation_m: mat::<3, 1>(path, "extrinsics.translation_m", &e.translation_m)?,
        }),
        None => None,
    };
    let rectification = match &t.rectification {
        Some(r) => Some(Rectification {
            r_left: mat(path, "rectification.r_left", &r.r_left)?,
            r_right: mat(path, "rectification.r_right", &r.r_right)?,
            p_left: mat(path, "rectification.p_left", &r.p_left)?,
            p_right: mat(path, "rectification.p_right", &r.p_right)?,
            size: None,
        }),
        None => None,
    };
    let baseline_m = match (&extrinsics, t.baseline_m, &rectification) {
        (_, Some(b), _) => b,
        (Some(e), None, _) => e.translation_m.norm(),
        (None, None, Some(r)) => (r.p_left[(0, 3)] - r.p_right[(0, 3)]) / r.p_left[(0, 0)],
        (None, None, None) => return Err(CalibError::missing(path, "extrinsics (or baseline_m)")),
    };
    let calib = StereoCalibration {
        image_size: Some(ImageSize {
            width: t.width,
            height: t.height,
        }),
        left,
        right,
        extrinsics,
        rectification,
        rectified: t.rectified,
        baseline_m,
        source: path.display().to_string(),
        format: CalibFormat::ParallaxToml,
        notes: Vec::new(),
    };
    calib.validate(path)?;
    Ok(calib)
}

fn row_major<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<f64> {
    (0..R)
        .flat_map(|r| (0..C).map(move |c| m[(r, c)]))
        .collect()
}

/// Writes a calibration as Parallax TOML (loses nothing `load_calibration` reads back,
/// except the rectified image size when it differs from the raw size).
pub fn calibration_to_toml(calib: &StereoCalibration) -> Result<String, CalibError> {
    let size = calib.image_size.ok_or_else(|| {
        CalibError::invalid(
            Path::new(&calib.source),
            "image size unknown; cannot write TOML",
        )
    })?;
    let cam = |c: &CameraIntrinsics| TomlCamera {
        k: row_major(&c.k),
        distortion_model: c.distortion.model,
        distortion: c.distortion.coeffs.clone(),
    };
    let t = TomlCalibration {
        width: size.width,
        height: size.height,
        rectified: calib.rectified,
        baseline_m: calib.extrinsics.is_none().then_some(calib.baseline_m),
        left: cam(&calib.left),
        right: cam(&calib.right),
        extrinsics: calib.extrinsics.as_ref().map(|e| TomlExtrinsics {
            rotation: row_major(&e.rotation),
            translation_m: e.translation_m.iter().copied().collect(),
        }),
        rectification: calib.rectification.as_ref().map(|r| TomlRectification {
            r_left: row_major(&r.r_left),
            r_right: row_major(&r.r_right),
            p_left: row_major::<3, 4>(&r.p_left),
            p_right: row_major::<3, 4>(&r.p_right),
        }),
    };
    toml::to_string(&t).map_err(|source| CalibError::Encode {
        path: calib.source.clone().into(),
        source,
    })
}
