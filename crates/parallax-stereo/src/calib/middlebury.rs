//! Middlebury 2014 / ETH3D `calib.txt`: `cam0=[f 0 cx; 0 f cy; 0 0 1]`, `cam1=[…]`,
//! `doffs`, `baseline` (millimetres), `width`, `height`, `ndisp` and optional extras
//! (`isint`, `vmin`, `vmax`, `dyavg`, `dymax`). The pair is rectified. Also the writer of
//! this format for rectified output.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Matrix3;

use super::model::{
    check_camera_matrix, image_size_from_numbers, CalibFormat, RectifiedGeometry, StereoCalibration,
};
use crate::error::CalibError;

const MM_PER_M: f64 = 1000.0;
/// Tolerance (px) between the file's `doffs` and `cx1 - cx0`.
const DOFFS_TOLERANCE_PX: f64 = 1e-3;

/// True when `text` has Middlebury keys.
pub(crate) fn looks_like(text: &str) -> bool {
    text.lines().any(|l| l.trim_start().starts_with("cam0="))
}

fn parse_matrix(
    path: &Path,
    key: &str,
    line: usize,
    value: &str,
) -> Result<Matrix3<f64>, CalibError> {
    let inner = value
        .trim()
        .strip_prefix('[')
        .and_then(|v| v.strip_suffix(']'))
        .ok_or_else(|| CalibError::Syntax {
            path: path.to_path_buf(),
            line,
            message: format!("{key}: expected [a b c; d e f; g h i]"),
        })?;
    let values = inner
        .split(|c: char| c == ';' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>().map_err(|_| CalibError::Syntax {
                path: path.to_path_buf(),
                line,
                message: format!("{key}: matrix entry {t:?} is not a number"),
            })
        })
        .collect::<Result<Vec<f64>, _>>()?;
    if values.len() != 9 {
        return Err(CalibError::Syntax {
            path: path.to_path_buf(),
            line,
            message: format!("{key}: expected 9 numbers, found {}", values.len()),
        });
    }
    Ok(Matrix3::from_row_slice(&values))
}

/// Parses a `calib.txt`.
pub(crate) fn parse(path: &Path, text: &str) -> Result<StereoCalibration, CalibError> {
    parse_middlebury(path, text).map(|f| f.calibration)
}

/// A parsed Middlebury 2014 / ETH3D `calib.txt`: the calibration, and every key of the
/// file for the extras other tools add (`ndisp`, Parallax's `camera_height_m`, ...).
#[derive(Clone, Debug)]
pub struct MiddleburyFile {
    pub calibration: StereoCalibration,
    path: std::path::PathBuf,
    /// key -> (line, value)
    keys: HashMap<String, (usize, String)>,
}

impl MiddleburyFile {
    /// The number under `key`, `None` when absent; an error names the file and line.
    pub fn number(&self, key: &str) -> Result<Option<f64>, CalibError> {
        number_of(&self.keys, &self.path, key)
    }
}

fn number_of(
    keys: &HashMap<String, (usize, String)>,
    path: &Path,
    key: &str,
) -> Result<Option<f64>, CalibError> {
    match keys.get(key) {
        None => Ok(None),
        Some((line, v)) => v
            .parse::<f64>()
            .map(Some)
            .map_err(|source| CalibError::Number {
                path: path.to_path_buf(),
                line: *line,
                key: key.to_string(),
                source,
            }),
    }
}

/// Parses a `calib.txt` and keeps its keys (see [`MiddleburyFile::number`]).
pub fn parse_middlebury(path: &Path, text: &str) -> Result<MiddleburyFile, CalibError> {
    let mut scalars: HashMap<String, (usize, String)> = HashMap::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (key, value) = line.split_once('=').ok_or_else(|| CalibError::Syntax {
            path: path.to_path_buf(),
            line: i + 1,
            message: format!("expected key=value, found `{line}`"),
        })?;
        scalars.insert(key.trim().to_string(), (i + 1, value.trim().to_string()));
    }
    let get = |key: &str| {
        scalars
            .get(key)
            .ok_or_else(|| CalibError::missing(path, key))
    };
    let number = |key: &str| number_of(&scalars, path, key);
    let (l0, v0) = get("cam0")?;
    let k0 = parse_matrix(path, "cam0", *l0, v0)?;
    let (l1, v1) = get("cam1")?;
    let k1 = parse_matrix(path, "cam1", *l1, v1)?;
    check_camera_matrix(path, "cam0", &k0)?;
    check_camera_matrix(path, "cam1", &k1)?;
    let baseline_mm = number("baseline")?.ok_or_else(|| CalibError::missing(path, "baseline"))?;
    let mut notes = Vec::new();
    if let Some(doffs) = number("doffs")? {
        if !doffs.is_finite() {
            return Err(CalibError::bad(
                path,
                "doffs",
                "expected a finite number of pixels",
            ));
        }
        let derived = k1[(0, 2)] - k0[(0, 2)];
        if (doffs - derived).abs() > DOFFS_TOLERANCE_PX {
            notes.push(format!(
                "doffs = {doffs} differs from cx1 - cx0 = {derived}; using cx1 - cx0"
            ));
        }
    }
    let image_size = match (number("width")?, number("height")?) {
        (Some(w), Some(h)) => Some(image_size_from_numbers(path, "width/height", w, h)?),
        (None, None) => None,
        _ => {
            return Err(CalibError::bad(
                path,
                "width/height",
                "expected two positive integers",
            ))
        }
    };
    let baseline_m = baseline_mm / MM_PER_M;
    let calib = StereoCalibration::rectified_pinhole_pair(
        k0,
        k1,
        baseline_m,
        image_size,
        path.display().to_string(),
        CalibFormat::Middlebury,
        notes,
    );
    calib.validate(path)?;
    Ok(MiddleburyFile {
        calibration: calib,
        path: path.to_path_buf(),
        keys: scalars,
    })
}

/// The smallest range (m) the written `ndisp` should reach: a hint for matchers.
const NDISP_MIN_RANGE_M: f64 = 0.5;
/// `ndisp` is rounded up to a multiple of this (OpenCV's StereoBM requirement).
const NDISP_MULTIPLE: usize = 16;

/// Writes a rectified geometry as a Middlebury 2014 `calib.txt`.
pub fn geometry_to_middlebury(g: &RectifiedGeometry) -> String {
    let d_max = g
        .disparity_px(NDISP_MIN_RANGE_M)
        .clamp(1.0, g.width.max(1) as f64);
    let ndisp = (d_max.ceil() as usize).div_ceil(NDISP_MULTIPLE) * NDISP_MULTIPLE;
    format!(
        "cam0=[{f} 0 {cx0}; 0 {fy} {cy}; 0 0 1]\ncam1=[{f} 0 {cx1}; 0 {fy} {cy}; 0 0 1]\ndoffs={doffs}\nbaseline={b}\nwidth={w}\nheight={h}\nndisp={ndisp}\n",
        f = g.f_px,
        fy = g.fy_px,
        cx0 = g.cx_px,
        cx1 = g.cx_px + g.doffs_px,
        cy = g.cy_px,
        doffs = g.doffs_px,
        b = g.baseline_m * MM_PER_M,
        w = g.width,
        h = g.height,
    )
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_bad_number_names_file_line_and_key_and_keeps_the_parse_error_as_its_source() {
        let text = "cam0=[1000 0 300; 0 1000 200; 0 0 1]\ncam1=[1000 0 300; 0 1000 200; 0 0 1]\n\
                    doffs=0\nbaseline=abc\nwidth=640\nheight=480\n";
        let err = parse_middlebury(Path::new("calib.txt"), text)
            .map(|_| ())
            .unwrap_err();
        assert_eq!(err.to_string(), "calib.txt: line 4: baseline");
        let cause = err.source().map(ToString::to_string);
        assert_eq!(cause.as_deref(), Some("invalid float literal"));
    }
}
