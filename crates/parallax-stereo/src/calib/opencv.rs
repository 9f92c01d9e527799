//! OpenCV FileStorage YAML stereo calibrations (`stereo_calib.cpp`, Evision, Parallax's
//! own `calib/*.yml`): `cameraMatrix1/2` or `M1/M2`, `distCoeffs1/2` or `D1/D2`, `R`, `T`,
//! optional `R1/R2/P1/P2`, `imageSize` (or `image_width`/`image_height`).

use std::path::Path;

use nalgebra::{Matrix3, Matrix3x4, Vector3};
use yaml_rust2::Yaml;

use super::model::{
    check_camera_matrix, image_size_from_numbers, CalibFormat, CameraIntrinsics, Distortion,
    Extrinsics, ImageSize, Rectification, StereoCalibration,
};
use super::yaml::{fixed, matrix_any, matrix_opt, number};
use crate::error::CalibError;

/// A translation longer than this cannot be metres for a stereo rig: it is read as
/// millimetres (OpenCV's T is in the unit of the chessboard squares; many tools use mm).
const MAX_PLAUSIBLE_BASELINE_M: f64 = 5.0;
const MM_PER_M: f64 = 1000.0;

fn camera(
    path: &Path,
    doc: &Yaml,
    k_keys: &[&str],
    d_keys: &[&str],
) -> Result<CameraIntrinsics, CalibError> {
    let (_, _, k) = matrix_any(path, doc, k_keys)?;
    let k: Matrix3<f64> = fixed(path, k_keys[0], &k)?;
    check_camera_matrix(path, k_keys[0], &k)?;
    let (_, _, d) = matrix_any(path, doc, d_keys)?;
    let distortion =
        Distortion::from_opencv(&d).map_err(|m| CalibError::bad(path, d_keys[0], m))?;
    Ok(CameraIntrinsics { k, distortion })
}

fn image_size(path: &Path, doc: &Yaml) -> Result<Option<ImageSize>, CalibError> {
    if let Some((_, _, v)) = matrix_opt(path, doc, "imageSize")? {
        if v.len() != 2 {
            return Err(CalibError::bad(
                path,
                "imageSize",
                "expected [width, height]",
            ));
        }
        return image_size_from_numbers(path, "imageSize", v[0], v[1]).map(Some);
    }
    for (w, h) in [("image_width", "image_height"), ("width", "height")] {
        if !doc[w].is_badvalue() {
            let key = format!("{w}/{h}");
            return image_size_from_numbers(
                path,
                &key,
                number(path, doc, w)?,
                number(path, doc, h)?,
            )
            .map(Some);
        }
    }
    Ok(None)
}

/// Reads an OpenCV stereo YAML document.
pub(crate) fn from_yaml(path: &Path, doc: &Yaml) -> Result<StereoCalibration, CalibError> {
    let has_stereo = ["cameraMatrix1", "M1", "K1"]
        .iter()
        .any(|k| !doc[*k].is_badvalue());
    if !has_stereo && !doc["camera_matrix"].is_badvalue() {
        return Err(CalibError::invalid(
            path,
            "this is a one-camera calibration (camera_matrix); a stereo rig needs cameraMatrix1/cameraMatrix2 (or M1/M2), distCoeffs1/2, R and T",
        ));
    }
    let left = camera(
        path,
        doc,
        &["cameraMatrix1", "M1", "K1"],
        &["distCoeffs1", "D1"],
    )?;
    let right = match camera(path, doc, &["cameraMatrix2", "M2", "K2"], &["distCoeffs2", "D2"]) {
        Err(CalibError::MissingKey { key, .. }) if key.starts_with("cameraMatrix2") => {
            return Err(CalibError::invalid(
                path,
                "only the first camera is calibrated here (cameraMatrix1, no cameraMatrix2): a stereo rig needs both cameras, R and T",
            ))
        }
        other => other?,
    };
    let (_, _, r) = matrix_any(path, doc, &["R"])?;
    let rotation: Matrix3<f64> = fixed(path, "R", &r)?;
    let (_, _, t) = matrix_any(path, doc, &["T"])?;
    let mut translation: Vector3<f64> = fixed::<3, 1>(path, "T", &t)?;
    let mut notes = Vec::new();
    let mut to_metres = 1.0;
    if translation.norm() > MAX_PLAUSIBLE_BASELINE_M {
        to_metres = 1.0 / MM_PER_M;
        notes.push(format!(
            "T = {:.3} is longer than {MAX_PLAUSIBLE_BASELINE_M} m, so it was read as millimetres",
            translation.norm()
        ));
        translation *= to_metres;
    }
    let rectification = match (
        matrix_opt(path, doc, "R1")?,
        matrix_opt(path, doc, "R2")?,
        matrix_opt(path, doc, "P1")?,
        matrix_opt(path, doc, "P2")?,
    ) {
        (Some(r1), Some(r2), Some(p1), Some(p2)) => {
            let mut p_left: Matrix3x4<f64> = fixed(path, "P1", &p1.2)?;
            let mut p_right: Matrix3x4<f64> = fixed(path, "P2", &p2.2)?;
            for p in [&mut p_left, &mut p_right] {
                for row in 0..3 {
                    p[(row, 3)] *= to_metres;
                }
            }
            Some(Rectification {
                r_left: fixed(path, "R1", &r1.2)?,
                r_right: fixed(path, "R2", &r2.2)?,
                p_left,
                p_right,
                size: None,
            })
        }
        _ => None,
    };
    let calib = StereoCalibration {
        image_size: image_size(path, doc)?,
        left,
        right,
        baseline_m: translation.norm(),
        extrinsics: Some(Extrinsics {
            rotation,
            translation_m: translation,
        }),
        rectification,
        rectified: false,
        source: path.display().to_string(),
        format: CalibFormat::OpenCvYaml,
        notes,
    };
    calib.validate(path)?;
    Ok(calib)
}

/// One `!!opencv-matrix` entry, full precision.
fn write_matrix(out: &mut String, key: &str, rows: usize, cols: usize, data: &[f64]) {
    let values: Vec<String> = data.iter().map(|v| format!("{v:.17e}")).collect();
    out.push_str(&format!(
        "{key}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {} ]\n",
        values.join(", ")
    ));
}

fn row_major<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<f64> {
    (0..R)
        .flat_map(|r| (0..C).map(move |c| m[(r, c)]))
        .collect()
}

/// Writes a raw (unrectified) rig as OpenCV FileStorage YAML: `imageSize`, `M1`, `D1`,
/// `M2`, `D2`, `R`, `T` (metres), and the Bouguet rectification `R1`, `R2`, `P1`, `P2`,
/// `Q` of OpenCV's default scaling (alpha −1), as `stereoRectify` gives them. Read back by
/// [`crate::load_calibration`] (which recomputes the rectification from R and T with the
/// caller's alpha).
pub fn calibration_to_opencv_yaml(calib: &StereoCalibration) -> Result<String, CalibError> {
    let path = Path::new(&calib.source);
    let size = calib
        .image_size
        .ok_or_else(|| CalibError::invalid(path, "image size unknown; cannot write OpenCV YAML"))?;
    let ext = calib.extrinsics.as_ref().ok_or_else(|| {
        CalibError::invalid(path, "no extrinsics (R, T); cannot write OpenCV YAML")
    })?;
    let rect = crate::rectify::stereo_rectify(calib, crate::rectify::ALPHA_DEFAULT)
        .map_err(|e| CalibError::invalid(path, e.to_string()))?;
    let r = &rect.rectification;
    let mut out = String::from("%YAML:1.0\n---\n");
    out.push_str(&format!("imageSize: [ {}, {} ]\n", size.width, size.height));
    for n in &calib.notes {
        out.push_str(&format!("# {n}\n"));
    }
    let dist = |d: &Distortion| -> Vec<f64> {
        if d.coeffs.is_empty() {
            vec![0.0; 5]
        } else {
            d.coeffs.clone()
        }
    };
    for (key, cam) in [("1", &calib.left), ("2", &calib.right)] {
        write_matrix(&mut out, &format!("M{key}"), 3, 3, &row_major(&cam.k));
        let d = dist(&cam.distortion);
        write_matrix(&mut out, &format!("D{key}"), 1, d.len(), &d);
    }
    write_matrix(&mut out, "R", 3, 3, &row_major(&ext.rotation));
    write_matrix(&mut out, "T", 3, 1, ext.translation_m.as_slice());
    write_matrix(&mut out, "R1", 3, 3, &row_major(&r.r_left));
    write_matrix(&mut out, "R2", 3, 3, &row_major(&r.r_right));
    write_matrix(&mut out, "P1", 3, 4, &row_major(&r.p_left));
    write_matrix(&mut out, "P2", 3, 4, &row_major(&r.p_right));
    let f = r.p_left[(0, 0)];
    let (cx, cy) = (r.p_left[(0, 2)], r.p_left[(1, 2)]);
    let tx = r.p_right[(0, 3)] / r.p_right[(0, 0)];
    let q = [
        1.0,
        0.0,
        0.0,
        -cx,
        0.0,
        1.0,
        0.0,
        -cy,
        0.0,
        0.0,
        0.0,
        f,
        0.0,
        0.0,
        -1.0 / tx,
        (cx - r.p_right[(0, 2)]) / tx,
    ];
    write_matrix(&mut out, "Q", 4, 4, &q);
    Ok(out)
}
