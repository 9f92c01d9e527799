//! KITTI calibrations: the stereo benchmarks' `calib/NNNNNN.txt` (`P0..P3`, rectified
//! 3x4 projections; cameras 0/1 grey, 2/3 colour) and the raw `calib_cam_to_cam.txt`
//! (`K_xx`, `D_xx`, `R_xx`, `T_xx`, `S_xx` of the unrectified cameras, `R_rect_xx`,
//! `P_rect_xx`, `S_rect_xx` of the rectification, all relative to camera 0).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Matrix3x4, Vector3};

use super::file::read;
use super::model::{
    check_camera_matrix, image_size_from_numbers, CalibFormat, CameraIntrinsics, Distortion,
    Extrinsics, ImageSize, Rectification, StereoCalibration,
};
use crate::error::CalibError;

/// The grey pair (cameras 0 and 1): what format detection loads from a KITTI file.
const DEFAULT_PAIR: (u8, u8) = (0, 1);

/// `key: n n n …` lines; lines whose values are not numbers (e.g. `calib_time`) are skipped.
fn parse_keys(text: &str) -> HashMap<String, Vec<f64>> {
    let mut map = HashMap::new();
    for line in text.lines() {
        let Some((key, value)) = line.split_once(':') else {
            continue;
        };
        let values: Result<Vec<f64>, _> = value.split_whitespace().map(str::parse::<f64>).collect();
        if let Ok(values) = values {
            if !values.is_empty() {
                map.insert(key.trim().to_string(), values);
            }
        }
    }
    map
}

/// True for a `P0..P3` file.
pub(crate) fn looks_like_projections(text: &str) -> bool {
    text.lines().any(|l| l.starts_with("P0:")) && text.lines().any(|l| l.starts_with("P1:"))
}

/// True for a raw `calib_cam_to_cam.txt`.
pub(crate) fn looks_like_cam_to_cam(text: &str) -> bool {
    text.lines().any(|l| l.starts_with("K_00:"))
        || text.lines().any(|l| l.starts_with("P_rect_00:"))
}

fn get<'a>(
    path: &Path,
    map: &'a HashMap<String, Vec<f64>>,
    key: &str,
    len: usize,
) -> Result<&'a [f64], CalibError> {
    let v = map.get(key).ok_or_else(|| CalibError::missing(path, key))?;
    if v.len() != len {
        return Err(CalibError::bad(
            path,
            key,
            format!("expected {len} numbers, found {}", v.len()),
        ));
    }
    Ok(v)
}

fn projection(
    path: &Path,
    map: &HashMap<String, Vec<f64>>,
    key: &str,
) -> Result<Matrix3x4<f64>, CalibError> {
    let p = Matrix3x4::from_row_slice(get(path, map, key, 12)?);
    let k: Matrix3<f64> = p.fixed_view::<3, 3>(0, 0).into();
    check_camera_matrix(path, key, &k)?;
    Ok(p)
}

/// Reads cameras `left`/`right` (0..=3) of a `P0..P3` file: an already rectified pair;
/// baseline `(P_left[0,3] - P_right[0,3]) / fx`. The file has no image size.
pub fn load_kitti_projections(
    path: &Path,
    left: u8,
    right: u8,
) -> Result<StereoCalibration, CalibError> {
    let text = read(path)?;
    projections(path, &text, left, right)
}

pub(crate) fn projections(
    path: &Path,
    text: &str,
    left: u8,
    right: u8,
) -> Result<StereoCalibration, CalibError> {
    let map = parse_keys(text);
    let pl = projection(path, &map, &format!("P{left}"))?;
    let pr = projection(path, &map, &format!("P{right}"))?;
    let f = pl[(0, 0)];
    let baseline_m = (pl[(0, 3)] - pr[(0, 3)]) / f;
    let calib = StereoCalibration::rectified_pinhole_pair(
        pl.fixed_view::<3, 3>(0, 0).into(),
        pr.fixed_view::<3, 3>(0, 0).into(),
        baseline_m,
        None,
        path.display().to_string(),
        CalibFormat::KittiProjections,
        vec![format!(
            "KITTI cameras P{left} (left) and P{right} (right); image size not in the file"
        )],
    );
    calib.validate(path)?;
    Ok(calib)
}

fn size(path: &Path, map: &HashMap<String, Vec<f64>>, key: &str) -> Result<ImageSize, CalibError> {
    let s = get(path, map, key, 2)?;
    image_size_from_numbers(path, key, s[0], s[1])
}

/// Reads cameras `left`/`right` (0..=3) of a raw `calib_cam_to_cam.txt`: the unrectified
/// cameras with their pose, and KITTI's rectification (`R_rect_00` applied to camera 0
/// coordinates, `P_rect_xx` from there).
pub fn load_kitti_cam_to_cam(
    path: &Path,
    left: u8,
    right: u8,
) -> Result<StereoCalibration, CalibError> {
    let text = read(path)?;
    cam_to_cam(path, &text, left, right)
}

pub(crate) fn cam_to_cam(
    path: &Path,
    text: &str,
    left: u8,
    right: u8,
) -> Result<StereoCalibration, CalibError> {
    let map = parse_keys(text);
    let camera = |i: u8| -> Result<(CameraIntrinsics, Matrix3<f64>, Vector3<f64>), CalibError> {
        let key = format!("K_{i:02}");
        let k = Matrix3::from_row_slice(get(path, &map, &key, 9)?);
        check_camera_matrix(path, &key, &k)?;
        let dkey = format!("D_{i:02}");
        let d = map
            .get(&dkey)
            .ok_or_else(|| CalibError::missing(path, &dkey))?;
        let distortion = Distortion::from_opencv(d).map_err(|m| CalibError::bad(path, &dkey, m))?;
        let r = Matrix3::from_row_slice(get(path, &map, &format!("R_{i:02}"), 9)?);
        let t = Vector3::from_row_slice(get(path, &map, &format!("T_{i:02}"), 3)?);
        Ok((CameraIntrinsics { k, distortion }, r, t))
    };
    let (cam_l, r_l, t_l) = camera(left)?;
    let (cam_r, r_r, t_r) = camera(right)?;
    // x_i = R_i x_0 + T_i, so x_r = R_r R_l^T (x_l - T_l) + T_r.
    let rotation = r_r * r_l.transpose();
    let translation_m = t_r - rotation * t_l;
    let raw_size = size(path, &map, &format!("S_{left:02}"))?;
    let rect_r0 = Matrix3::from_row_slice(get(path, &map, "R_rect_00", 9)?);
    let rectification = Rectification {
        // A camera-i point maps to camera 0 by R_i^T (x_i - T_i), then R_rect_00 rotates it.
        r_left: rect_r0 * r_l.transpose(),
        r_right: rect_r0 * r_r.transpose(),
        p_left: projection(path, &map, &format!("P_rect_{left:02}"))?,
        p_right: projection(path, &map, &format!("P_rect_{right:02}"))?,
        size: Some(size(path, &map, &format!("S_rect_{left:02}"))?),
    };
    let calib = StereoCalibration {
        image_size: Some(raw_size),
        left: cam_l,
        right: cam_r,
        baseline_m: translation_m.norm(),
        extrinsics: Some(Extrinsics {
            rotation,
            translation_m,
        }),
        rectification: Some(rectification),
        rectified: false,
        source: path.display().to_string(),
        format: CalibFormat::KittiCamToCam,
        notes: vec![format!(
            "KITTI raw cameras {left:02} (left) and {right:02} (right)"
        )],
    };
    calib.validate(path)?;
    Ok(calib)
}

/// The default pair of either KITTI format.
pub(crate) fn default_pair() -> (u8, u8) {
    DEFAULT_PAIR
}
