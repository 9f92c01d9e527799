//! The result of a calibration as a rig ([`to_calibration`]) and as a report
//! ([`CalibrationReport`]: RMS per view, the views dropped and why, the image's coverage
//! by the corners; JSON through serde, text through [`CalibrationReport::to_text`]).

use nalgebra::Matrix3;
use parallax_stereo::calib::{CalibFormat, CameraIntrinsics, Extrinsics, StereoCalibration};
use parallax_stereo::rectify::{stereo_rectify, ALPHA_DEFAULT};
use parallax_stereo::{DistortionModel, ImageSize};
use serde::Serialize;

use crate::error::CalibrateError;
use crate::refine::{Camera, StereoSolution};

/// Cells across and down the image over which coverage is counted.
pub const COVERAGE_CELLS: (usize, usize) = (8, 6);

/// The rig of a solution (object points in metres, so T is in metres), with the Bouguet
/// rectification of OpenCV's default scaling.
pub fn to_calibration(
    s: &StereoSolution,
    size: ImageSize,
    source: &str,
    notes: Vec<String>,
) -> Result<StereoCalibration, CalibrateError> {
    let intr = |c: &Camera| CameraIntrinsics {
        k: c.k(),
        distortion: c.distortion.clone(),
    };
    let mut calib = StereoCalibration {
        image_size: Some(size),
        left: intr(&s.left),
        right: intr(&s.right),
        extrinsics: Some(Extrinsics {
            rotation: s.rotation,
            translation_m: s.translation,
        }),
        rectification: None,
        rectified: false,
        baseline_m: s.translation.norm(),
        source: source.to_string(),
        format: CalibFormat::Derived,
        notes,
    };
    // a rig Bouguet cannot rectify (a vertical one) is still a calibration: kept without
    // R1/R2/P1/P2, with a note (the OpenCV and ROS writers then say why they cannot write it)
    match stereo_rectify(&calib, ALPHA_DEFAULT) {
        Ok(rect) => calib.rectification = Some(rect.rectification),
        Err(e) => calib.notes.push(format!("no rectification: {e}")),
    }
    Ok(calib)
}

/// One camera's result.
#[derive(Clone, Debug, Serialize)]
pub struct CameraReport {
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    pub distortion: Vec<f64>,
}

impl CameraReport {
    fn of(c: &Camera) -> Self {
        Self {
            fx_px: c.fx,
            fy_px: c.fy,
            cx_px: c.cx,
            cy_px: c.cy,
            distortion: c.distortion.coeffs.clone(),
        }
    }
}

/// A view used in the calibration.
#[derive(Clone, Debug, Serialize)]
pub struct ViewReport {
    pub left: String,
    pub right: String,
    pub rms_px: f64,
    pub rms_left_px: f64,
    pub rms_right_px: f64,
    pub corners_left: Vec<[f64; 2]>,
    pub corners_right: Vec<[f64; 2]>,
    /// Projected − detected, px, per corner.
    pub residuals_left: Vec<[f64; 2]>,
    pub residuals_right: Vec<[f64; 2]>,
}

/// A view left out, and why.
#[derive(Clone, Debug, Serialize)]
pub struct DroppedView {
    pub left: String,
    pub right: String,
    pub reason: String,
}

/// Share of the image's [`COVERAGE_CELLS`] holding at least one corner.
#[derive(Clone, Debug, Serialize)]
pub struct Coverage {
    pub cells_x: usize,
    pub cells_y: usize,
    pub left: f64,
    pub right: f64,
}

/// Share of the image's [`COVERAGE_CELLS`] that hold at least one of `points`.
pub fn coverage<'a>(points: impl Iterator<Item = &'a [f64; 2]>, size: ImageSize) -> f64 {
    let (nx, ny) = COVERAGE_CELLS;
    let mut hit = vec![false; nx * ny];
    for p in points {
        let cx = (p[0] / size.width as f64 * nx as f64).floor();
        let cy = (p[1] / size.height as f64 * ny as f64).floor();
        if cx >= 0.0 && cy >= 0.0 && (cx as usize) < nx && (cy as usize) < ny {
            hit[cy as usize * nx + cx as usize] = true;
        }
    }
    hit.iter().filter(|&&h| h).count() as f64 / (nx * ny) as f64
}

/// Board description in the report.
#[derive(Clone, Debug, Serialize)]
pub struct BoardReport {
    pub cols: usize,
    pub rows: usize,
    pub square_m: f64,
}

/// Everything a calibration run reports.
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationReport {
    /// Stereo RMS reprojection error over every corner of both images, px.
    pub rms_px: f64,
    /// Each camera calibrated alone, px.
    pub mono_rms_left_px: f64,
    pub mono_rms_right_px: f64,
    pub views_used: usize,
    pub views_dropped: usize,
    pub board: BoardReport,
    pub distortion_model: String,
    pub width: usize,
    pub height: usize,
    pub left: CameraReport,
    pub right: CameraReport,
    /// Right-from-left rotation, row-major.
    pub rotation: Vec<f64>,
    pub translation_m: [f64; 3],
    pub baseline_m: f64,
    pub coverage: Coverage,
    pub views: Vec<ViewReport>,
    pub dropped: Vec<DroppedView>,
    /// Distortion coefficients held at 0 (by `--fix`, or for little coverage), by name.
    pub held_at_zero: Vec<String>,
    /// Warnings about the result (e.g. little coverage of the image).
    pub notes: Vec<String>,
    /// Files written.
    pub outputs: Vec<String>,
}

/// Below this share of covered cells the report warns that the distortion is extrapolated,
/// and `parallax calibrate` holds the higher radial terms at 0 unless told otherwise.
pub const LOW_COVERAGE: f64 = 0.5;

/// The distortion coefficients (indices in the model's OpenCV order) to hold at 0 when the
/// corners cover less than [`LOW_COVERAGE`] of the image: the radial terms above k1, which
/// the boards cannot constrain beyond their reach (the fitted polynomial then extrapolates
/// wildly where the scene is; on the Evision webcam, 31 % coverage, k2 = -2.9 and k3 = 9.1).
/// ROS camera_calibration likewise fits two radial terms by default.
pub fn higher_radial_terms(model: DistortionModel) -> &'static [usize] {
    match model {
        // k1 k2 p1 p2 k3: hold k2, k3
        DistortionModel::PlumbBob => &[1, 4],
        // k1 k2 p1 p2 k3 k4 k5 k6: hold k2, k3 and the denominator's k4-k6
        DistortionModel::RationalPolynomial => &[1, 4, 5, 6, 7],
        // k1 k2 k3 k4 (of θ): hold k3, k4
        DistortionModel::Equidistant => &[2, 3],
        DistortionModel::None => &[],
    }
}

/// Names and corners of a used view (the solution's views in the same order).
#[derive(Clone, Debug)]
pub struct UsedView {
    pub left: String,
    pub right: String,
    pub corners_left: Vec<[f64; 2]>,
    pub corners_right: Vec<[f64; 2]>,
}

impl CalibrationReport {
    pub fn new(
        s: &StereoSolution,
        used: Vec<UsedView>,
        dropped: Vec<DroppedView>,
        board: BoardReport,
        model: DistortionModel,
        size: ImageSize,
    ) -> Self {
        let rot: &Matrix3<f64> = &s.rotation;
        let coverage = Coverage {
            cells_x: COVERAGE_CELLS.0,
            cells_y: COVERAGE_CELLS.1,
            left: coverage(used.iter().flat_map(|v| v.corners_left.iter()), size),
            right: coverage(used.iter().flat_map(|v| v.corners_right.iter()), size),
        };
        let views = used
            .into_iter()
            .zip(&s.views)
            .map(|(u, r)| ViewReport {
                left: u.left,
                right: u.right,
                rms_px: r.rms_px(),
                rms_left_px: r.rms_left_px(),
                rms_right_px: r.rms_right_px(),
                corners_left: u.corners_left,
                corners_right: u.corners_right,
                residuals_left: r.left.clone(),
                residuals_right: r.right.clone(),
            })
            .collect::<Vec<_>>();
        Self {
            rms_px: s.rms_px,
            mono_rms_left_px: s.mono_rms_px[0],
            mono_rms_right_px: s.mono_rms_px[1],
            views_used: views.len(),
            views_dropped: dropped.len(),
            board,
            distortion_model: model.ros_name().to_string(),
            width: size.width,
            height: size.height,
            left: CameraReport::of(&s.left),
            right: CameraReport::of(&s.right),
            rotation: (0..3)
                .flat_map(|r| (0..3).map(move |c| rot[(r, c)]))
                .collect(),
            translation_m: [s.translation.x, s.translation.y, s.translation.z],
            baseline_m: s.translation.norm(),
            notes: if coverage.left.min(coverage.right) < LOW_COVERAGE {
                vec![format!(
                    "the corners cover only {:.0} % / {:.0} % of the left / right image's cells: outside them the distortion is extrapolated; add views with the board near the edges and corners (unless --fix says otherwise, the higher radial terms are held at 0)",
                    coverage.left * 100.0,
                    coverage.right * 100.0
                )]
            } else {
                Vec::new()
            },
            coverage,
            views,
            dropped,
            held_at_zero: Vec::new(),
            outputs: Vec::new(),
        }
    }

    /// The report for people.
    pub fn to_text(&self) -> String {
        let mut t = String::new();
        t.push_str(&format!(
            "stereo calibration: {} views used, {} dropped; board {}x{} inner corners, {} m squares; {} distortion; {}x{} px\n",
            self.views_used, self.views_dropped, self.board.cols, self.board.rows,
            self.board.square_m, self.distortion_model, self.width, self.height
        ));
        t.push_str(&format!(
            "RMS reprojection error  stereo {:.4} px  (left alone {:.4} px, right alone {:.4} px)\n",
            self.rms_px, self.mono_rms_left_px, self.mono_rms_right_px
        ));
        for (name, c) in [("left ", &self.left), ("right", &self.right)] {
            t.push_str(&format!(
                "{name} camera  fx {:.3}  fy {:.3}  cx {:.3}  cy {:.3} px  distortion [{}]\n",
                c.fx_px,
                c.fy_px,
                c.cx_px,
                c.cy_px,
                c.distortion
                    .iter()
                    .map(|v| format!("{v:.6}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        t.push_str(&format!(
            "right from left  T = ({:.2}, {:.2}, {:.2}) mm, baseline {:.2} mm\n",
            self.translation_m[0] * 1e3,
            self.translation_m[1] * 1e3,
            self.translation_m[2] * 1e3,
            self.baseline_m * 1e3
        ));
        t.push_str(&format!(
            "coverage  {:.0} % (left), {:.0} % (right) of the image's {}x{} cells hold a corner\n",
            self.coverage.left * 100.0,
            self.coverage.right * 100.0,
            self.coverage.cells_x,
            self.coverage.cells_y
        ));
        t.push_str("view                                      rms px  left px  right px\n");
        for v in &self.views {
            t.push_str(&format!(
                "{:<40}  {:>6.3}  {:>7.3}  {:>8.3}\n",
                short(&v.left),
                v.rms_px,
                v.rms_left_px,
                v.rms_right_px
            ));
        }
        for n in &self.notes {
            t.push_str(&format!("note: {n}\n"));
        }
        for d in &self.dropped {
            t.push_str(&format!(
                "dropped {} / {}: {}\n",
                short(&d.left),
                short(&d.right),
                d.reason
            ));
        }
        t
    }
}

fn short(path: &str) -> &str {
    std::path::Path::new(path)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(path)
}
