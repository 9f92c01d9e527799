//! The calibration of a stereo rig ([`StereoCalibration`]) and its parts, with the checks
//! every loader applies ([`check_camera_matrix`], [`StereoCalibration::validate`]). The
//! loaders build these; nothing here knows a file format.

use std::path::Path;

use nalgebra::{Matrix3, Matrix3x4, Vector3};

use crate::error::{CalibError, StereoError};

/// The formats Parallax reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibFormat {
    OpenCvYaml,
    RosCameraInfo,
    Middlebury,
    KittiProjections,
    KittiCamToCam,
    ParallaxToml,
    /// Built in code (e.g. the output of rectification).
    Derived,
}

/// Lens distortion model, named as in ROS `camera_info`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistortionModel {
    /// No distortion (rectified or ideal pinhole).
    None,
    /// Brown-Conrady `k1 k2 p1 p2 [k3]`.
    PlumbBob,
    /// OpenCV rational `k1 k2 p1 p2 k3 k4 k5 k6 [s1 s2 s3 s4]` (thin prism terms optional).
    RationalPolynomial,
    /// Fisheye (Kannala-Brandt as OpenCV `fisheye`): `k1 k2 k3 k4` on theta.
    Equidistant,
}

impl DistortionModel {
    /// The ROS name (`plumb_bob`, `rational_polynomial`, `equidistant`, `none`).
    pub fn ros_name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::PlumbBob => "plumb_bob",
            Self::RationalPolynomial => "rational_polynomial",
            Self::Equidistant => "equidistant",
        }
    }

    /// Parses a ROS / Parallax model name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "none" | "" => Some(Self::None),
            "plumb_bob" | "radtan" | "brown" => Some(Self::PlumbBob),
            "rational_polynomial" => Some(Self::RationalPolynomial),
            "equidistant" | "fisheye" | "kannala_brandt" => Some(Self::Equidistant),
            _ => None,
        }
    }
}

/// A distortion model with its coefficients (OpenCV order; missing trailing terms are 0).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Distortion {
    pub model: DistortionModel,
    pub coeffs: Vec<f64>,
}

impl Distortion {
    /// No distortion.
    pub fn none() -> Self {
        Self {
            model: DistortionModel::None,
            coeffs: Vec::new(),
        }
    }

    /// The model implied by an OpenCV coefficient vector: 4 or 5 terms are plumb_bob,
    /// 8, 12 or 14 rational (tilt terms must be zero); all zeros is `None`.
    pub fn from_opencv(coeffs: &[f64]) -> Result<Self, String> {
        if coeffs.iter().all(|&c| c == 0.0) {
            return Ok(Self::none());
        }
        match coeffs.len() {
            4 | 5 => Ok(Self {
                model: DistortionModel::PlumbBob,
                coeffs: coeffs.to_vec(),
            }),
            8 | 12 | 14 => {
                if coeffs.len() == 14 && (coeffs[12] != 0.0 || coeffs[13] != 0.0) {
                    return Err("tilted-sensor terms (tau_x, tau_y) are not supported".into());
                }
                let rational_terms = coeffs[5..8].iter().any(|&c| c != 0.0)
                    || coeffs.iter().skip(8).any(|&c| c != 0.0);
                let model = if rational_terms {
                    DistortionModel::RationalPolynomial
                } else {
                    DistortionModel::PlumbBob
                };
                let keep = if model == DistortionModel::PlumbBob {
                    5
                } else {
                    coeffs.len().min(12)
                };
                Ok(Self {
                    model,
                    coeffs: coeffs[..keep].to_vec(),
                })
            }
            n => Err(format!(
                "expected 4, 5, 8, 12 or 14 distortion coefficients, found {n}"
            )),
        }
    }

    /// Coefficient `i`, 0 when absent.
    pub fn coeff(&self, i: usize) -> f64 {
        self.coeffs.get(i).copied().unwrap_or(0.0)
    }

    /// True when the model is `None` or all coefficients are zero.
    pub fn is_none(&self) -> bool {
        self.model == DistortionModel::None || self.coeffs.iter().all(|&c| c == 0.0)
    }
}

/// Image size in pixels: `parallax-image`'s one size type (serialized as
/// `{"width": .., "height": ..}`).
pub use parallax_image::ImageSize;

/// Largest image side a calibration file may state, pixels (as the PFM reader's limit).
pub const MAX_IMAGE_SIDE_PX: usize = 1 << 16;

/// The size a file states as two numbers under `key`: each must be a whole number in
/// 1..=[`MAX_IMAGE_SIDE_PX`] (a negative, fractional, NaN or huge value is an error,
/// never silently truncated or saturated by a cast).
pub(crate) fn image_size_from_numbers(
    path: &Path,
    key: &str,
    width: f64,
    height: f64,
) -> Result<ImageSize, CalibError> {
    let side = |v: f64| {
        (v.fract() == 0.0 && v >= 1.0 && v <= MAX_IMAGE_SIDE_PX as f64).then_some(v as usize)
    };
    match (side(width), side(height)) {
        (Some(width), Some(height)) => Ok(ImageSize { width, height }),
        _ => Err(CalibError::bad(
            path,
            key,
            format!(
                "image size {width} x {height}: expected two whole numbers in 1..={MAX_IMAGE_SIDE_PX} px"
            ),
        )),
    }
}

/// One camera of the rig as it was calibrated (raw images).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraIntrinsics {
    /// 3x3 camera matrix, pixels.
    pub k: Matrix3<f64>,
    pub distortion: Distortion,
}

impl CameraIntrinsics {
    pub fn fx_px(&self) -> f64 {
        self.k[(0, 0)]
    }
    pub fn fy_px(&self) -> f64 {
        self.k[(1, 1)]
    }
    pub fn cx_px(&self) -> f64 {
        self.k[(0, 2)]
    }
    pub fn cy_px(&self) -> f64 {
        self.k[(1, 2)]
    }
}

/// Pose of the right camera relative to the left: `x_right = rotation * x_left + translation_m`.
#[derive(Clone, Debug, PartialEq)]
pub struct Extrinsics {
    pub rotation: Matrix3<f64>,
    pub translation_m: Vector3<f64>,
}

/// Rectification given by the file (OpenCV R1/R2/P1/P2, ROS R/P, KITTI R_rect/P_rect).
#[derive(Clone, Debug, PartialEq)]
pub struct Rectification {
    pub r_left: Matrix3<f64>,
    pub r_right: Matrix3<f64>,
    pub p_left: Matrix3x4<f64>,
    pub p_right: Matrix3x4<f64>,
    /// Size of the rectified images (often the raw size).
    pub size: Option<ImageSize>,
}

/// The reprojection data of a rectified pair (what OpenCV keeps in `Q`).
///
/// Depth of a left pixel with disparity `d`: `Z = f_px * baseline_m / (d + doffs_px)`;
/// `X = (x - cx_px) Z / f_px`, `Y = (y - cy_px) Z / fy_px` (left camera optical frame).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RectifiedGeometry {
    pub width: usize,
    pub height: usize,
    /// Horizontal focal length of the rectified pair, pixels.
    pub f_px: f64,
    /// Vertical focal length (equal to `f_px` for Bouguet rectification).
    pub fy_px: f64,
    /// Left principal point.
    pub cx_px: f64,
    pub cy_px: f64,
    /// `cx_right - cx_left` (Middlebury `doffs`), pixels.
    pub doffs_px: f64,
    pub baseline_m: f64,
}

impl RectifiedGeometry {
    /// Depth in metres of disparity `d_px`, or `None` when `d + doffs <= 0` or `d` is invalid.
    pub fn depth_m(&self, d_px: f64) -> Option<f64> {
        let denom = d_px + self.doffs_px;
        (d_px.is_finite() && denom > 0.0).then(|| self.f_px * self.baseline_m / denom)
    }

    /// Disparity in pixels of a point at depth `z_m`.
    pub fn disparity_px(&self, z_m: f64) -> f64 {
        self.f_px * self.baseline_m / z_m - self.doffs_px
    }

    /// Geometry of the images decimated by `factor` (box average; pixel centres move).
    pub fn scaled(&self, factor: usize) -> Self {
        let s = factor as f64;
        Self {
            width: self.width / factor,
            height: self.height / factor,
            f_px: self.f_px / s,
            fy_px: self.fy_px / s,
            cx_px: scale_centre(self.cx_px, s),
            cy_px: scale_centre(self.cy_px, s),
            doffs_px: self.doffs_px / s,
            baseline_m: self.baseline_m,
        }
    }
}

/// A principal-point coordinate after box decimation: pixel centres are at
/// `x_new = (x_old + 0.5) / s - 0.5`.
fn scale_centre(c: f64, s: f64) -> f64 {
    (c + 0.5) / s - 0.5
}

/// Scales a camera or projection matrix (first two rows) for decimation by `s`.
fn scale_projection_rows<const C: usize>(
    m: &nalgebra::SMatrix<f64, 3, C>,
    s: f64,
) -> nalgebra::SMatrix<f64, 3, C> {
    // u' = (u + 0.5)/s - 0.5 = (u - (s - 1)/2) / s; in homogeneous form row0' = (row0 - (s-1)/2 row2)/s.
    let shift = (s - 1.0) / 2.0;
    let mut out = *m;
    for c in 0..C {
        out[(0, c)] = (m[(0, c)] - shift * m[(2, c)]) / s;
        out[(1, c)] = (m[(1, c)] - shift * m[(2, c)]) / s;
    }
    out
}

/// One stereo rig: both cameras, their relative pose, an optional file-given
/// rectification, and whether the images are already rectified.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoCalibration {
    /// Size of the (raw) images the calibration is for; `None` when the file does not say
    /// (KITTI `P0..P3`), filled from the first image by [`StereoCalibration::with_image_size`].
    pub image_size: Option<ImageSize>,
    pub left: CameraIntrinsics,
    pub right: CameraIntrinsics,
    /// Right-from-left pose; `None` for ROS files (which only carry R and P).
    pub extrinsics: Option<Extrinsics>,
    /// Rectification stored in the file, if any.
    pub rectification: Option<Rectification>,
    /// The images are already rectified: `left.k` / `right.k` are the rectified cameras
    /// and no remap is needed.
    pub rectified: bool,
    /// Baseline in metres (|T| or from the rectified projection).
    pub baseline_m: f64,
    /// The file(s) it came from, for messages.
    pub source: String,
    /// The format it was read from.
    pub format: CalibFormat,
    /// Assumptions the loader made (e.g. a translation read as millimetres).
    pub notes: Vec<String>,
}

impl StereoCalibration {
    /// A calibration of an already rectified pair from its geometry.
    pub fn from_geometry(g: &RectifiedGeometry, source: impl Into<String>) -> Self {
        let k_left = Matrix3::new(g.f_px, 0.0, g.cx_px, 0.0, g.fy_px, g.cy_px, 0.0, 0.0, 1.0);
        let mut k_right = k_left;
        k_right[(0, 2)] = g.cx_px + g.doffs_px;
        let size = ImageSize {
            width: g.width,
            height: g.height,
        };
        Self::rectified_pinhole_pair(
            k_left,
            k_right,
            g.baseline_m,
            Some(size),
            source.into(),
            CalibFormat::Derived,
            Vec::new(),
        )
    }

    /// An already rectified pair of undistorted pinhole cameras, the right one `baseline_m`
    /// along the left camera's x axis (Middlebury, ETH3D and KITTI `P` files are this).
    pub(crate) fn rectified_pinhole_pair(
        k_left: Matrix3<f64>,
        k_right: Matrix3<f64>,
        baseline_m: f64,
        image_size: Option<ImageSize>,
        source: String,
        format: CalibFormat,
        notes: Vec<String>,
    ) -> Self {
        Self {
            image_size,
            left: CameraIntrinsics {
                k: k_left,
                distortion: Distortion::none(),
            },
            right: CameraIntrinsics {
                k: k_right,
                distortion: Distortion::none(),
            },
            extrinsics: Some(Extrinsics {
                rotation: Matrix3::identity(),
                translation_m: Vector3::new(-baseline_m, 0.0, 0.0),
            }),
            rectification: None,
            rectified: true,
            baseline_m,
            source,
            format,
            notes,
        }
    }

    /// The rectified geometry: from the cameras when `rectified`, else from the
    /// file-given rectification (`P1/P2`); `None` when neither is known.
    pub fn geometry(&self) -> Option<RectifiedGeometry> {
        let size = self
            .rectification
            .as_ref()
            .and_then(|r| r.size)
            .filter(|_| !self.rectified)
            .or(self.image_size)
            .unwrap_or(ImageSize {
                width: 0,
                height: 0,
            });
        if self.rectified {
            return Some(RectifiedGeometry {
                width: size.width,
                height: size.height,
                f_px: self.left.fx_px(),
                fy_px: self.left.fy_px(),
                cx_px: self.left.cx_px(),
                cy_px: self.left.cy_px(),
                doffs_px: self.right.cx_px() - self.left.cx_px(),
                baseline_m: self.baseline_m,
            });
        }
        let r = self.rectification.as_ref()?;
        let f = r.p_left[(0, 0)];
        Some(RectifiedGeometry {
            width: size.width,
            height: size.height,
            f_px: f,
            fy_px: r.p_left[(1, 1)],
            cx_px: r.p_left[(0, 2)],
            cy_px: r.p_left[(1, 2)],
            doffs_px: r.p_right[(0, 2)] - r.p_left[(0, 2)],
            baseline_m: (r.p_left[(0, 3)] - r.p_right[(0, 3)]) / f,
        })
    }

    /// The calibration for images of `width x height`. A raw calibration whose file also
    /// gives the rectified projections and size (KITTI `calib_cam_to_cam.txt`:
    /// `P_rect_xx`, `S_rect_xx`) met by images of exactly the rectified size describes
    /// images that are already rectified (KITTI's `image_02`/`image_03`): it becomes the
    /// rectified pinhole pair of those projections, with a note saying so. Anything else
    /// is returned unchanged (the size check then reports a mismatch).
    pub fn for_image_size(self, width: usize, height: usize) -> Self {
        let size = ImageSize { width, height };
        let rect = match (&self.rectification, self.image_size) {
            (Some(r), Some(raw)) if !self.rectified && raw != size && r.size == Some(size) => {
                r.clone()
            }
            _ => return self,
        };
        let f = rect.p_left[(0, 0)];
        let baseline_m = (rect.p_left[(0, 3)] - rect.p_right[(0, 3)]) / f;
        let mut notes = self.notes.clone();
        notes.push(format!(
            "the images are {width}x{height}, the file's rectified size: taken as already rectified (its rectified projections, no remap)"
        ));
        Self::rectified_pinhole_pair(
            rect.p_left.fixed_view::<3, 3>(0, 0).into(),
            rect.p_right.fixed_view::<3, 3>(0, 0).into(),
            baseline_m,
            Some(size),
            self.source,
            self.format,
            notes,
        )
    }

    /// Fills an unknown image size (e.g. KITTI `P0..P3`), or checks a known one.
    pub fn with_image_size(mut self, width: usize, height: usize) -> Self {
        if self.image_size.is_none() {
            self.image_size = Some(ImageSize { width, height });
        }
        self
    }

    /// Errors when the calibration's image size differs from `width x height`.
    pub fn check_image_size(
        &self,
        width: usize,
        height: usize,
        image: &str,
    ) -> Result<(), StereoError> {
        match self.image_size {
            Some(s) if s.width != width || s.height != height => Err(StereoError::CalibSize {
                calib: self.source.clone(),
                image: image.to_string(),
                cw: s.width,
                ch: s.height,
                iw: width,
                ih: height,
            }),
            _ => Ok(()),
        }
    }

    /// The calibration of the same rig for images decimated by `factor` (1, 2 or 4) with a
    /// box average: focal lengths divide by the factor, pixel centres move to
    /// `(c + 0.5) / factor - 0.5`, distortion and extrinsics are unchanged.
    pub fn scaled(&self, factor: usize) -> Result<Self, CalibError> {
        if !matches!(factor, 1 | 2 | 4) {
            return Err(CalibError::invalid(
                Path::new(&self.source),
                format!("decimation factor {factor} is not supported (use 1, 2 or 4)"),
            ));
        }
        if factor == 1 {
            return Ok(self.clone());
        }
        let s = factor as f64;
        let mut out = self.clone();
        out.left.k = scale_projection_rows(&self.left.k, s);
        out.right.k = scale_projection_rows(&self.right.k, s);
        let shrink = |sz: ImageSize| ImageSize {
            width: sz.width / factor,
            height: sz.height / factor,
        };
        out.image_size = self.image_size.map(shrink);
        if let Some(r) = &mut out.rectification {
            r.p_left = scale_projection_rows(&r.p_left, s);
            r.p_right = scale_projection_rows(&r.p_right, s);
            r.size = r.size.map(shrink);
        }
        Ok(out)
    }

    /// Checks that both camera matrices are usable pinhole matrices (positive focal
    /// lengths, last row 0 0 1) and the baseline is positive and finite.
    pub(crate) fn validate(&self, path: &Path) -> Result<(), CalibError> {
        for (name, cam) in [
            ("left camera matrix", &self.left),
            ("right camera matrix", &self.right),
        ] {
            check_camera_matrix(path, name, &cam.k)?;
        }
        if !(self.baseline_m.is_finite() && self.baseline_m > 0.0) {
            return Err(CalibError::invalid(
                path,
                format!(
                    "baseline {} m is not positive (is the right camera left of the left one?)",
                    self.baseline_m
                ),
            ));
        }
        if let Some(size) = self.image_size {
            image_size_from_numbers(path, "image size", size.width as f64, size.height as f64)?;
        }
        if self.baseline_m > MAX_BASELINE_M {
            return Err(CalibError::invalid(
                path,
                format!(
                    "baseline {} m is implausible (expected 1 mm to {MAX_BASELINE_M} m; are the units millimetres?)",
                    self.baseline_m
                ),
            ));
        }
        for (name, cam) in [("left", &self.left), ("right", &self.right)] {
            if let Some(v) = cam.distortion.coeffs.iter().find(|v| !v.is_finite()) {
                return Err(CalibError::invalid(
                    path,
                    format!("{name} distortion coefficient {v} is not finite"),
                ));
            }
        }
        if let Some(e) = &self.extrinsics {
            check_rotation(path, "R", &e.rotation)?;
            if e.translation_m.iter().any(|v| !v.is_finite()) {
                return Err(CalibError::invalid(
                    path,
                    "translation T contains a non-finite value",
                ));
            }
        }
        if let Some(r) = &self.rectification {
            check_rotation(path, "rectification R (left)", &r.r_left)?;
            check_rotation(path, "rectification R (right)", &r.r_right)?;
            for (key, p) in [
                ("projection P (left)", &r.p_left),
                ("projection P (right)", &r.p_right),
            ] {
                check_projection(path, key, p)?;
            }
        }
        Ok(())
    }
}

/// How far a rotation may be from orthonormal (max |RᵀR − I| entry, |det − 1|) before it is
/// rejected: a matrix that is not a rotation must never reach the rotation routines.
const ROTATION_TOLERANCE: f64 = 1e-3;
/// Largest focal length accepted, px (a 100 000-px focal length is a telescope or a typo).
pub(crate) const MAX_FOCAL_PX: f64 = 1e5;
/// Largest baseline accepted, metres.
pub(crate) const MAX_BASELINE_M: f64 = 100.0;

/// A rotation must be finite and orthonormal with determinant +1.
pub(crate) fn check_rotation(path: &Path, key: &str, r: &Matrix3<f64>) -> Result<(), CalibError> {
    let singular = |message: String| CalibError::Singular {
        path: path.to_path_buf(),
        key: key.to_string(),
        message,
    };
    if r.iter().any(|v| !v.is_finite()) {
        return Err(singular("rotation contains a non-finite value".into()));
    }
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if !off.is_finite() || off > ROTATION_TOLERANCE {
        return Err(singular(format!(
            "not a rotation: RᵀR differs from the identity by {off:.3e} (tolerance {ROTATION_TOLERANCE})"
        )));
    }
    let det = r.determinant();
    if !det.is_finite() || (det - 1.0).abs() > ROTATION_TOLERANCE {
        return Err(singular(format!(
            "rotation has determinant {det:.4}, expected 1"
        )));
    }
    Ok(())
}

/// A projection matrix must be finite with a plausible positive focal length.
fn check_projection(path: &Path, key: &str, p: &Matrix3x4<f64>) -> Result<(), CalibError> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::Singular {
            path: path.to_path_buf(),
            key: key.to_string(),
            message: "contains a non-finite value".into(),
        });
    }
    check_focal(path, key, p[(0, 0)], p[(1, 1)])
}

/// Focal lengths in (0, MAX_FOCAL_PX].
fn check_focal(path: &Path, key: &str, fx: f64, fy: f64) -> Result<(), CalibError> {
    let ok = |f: f64| f > 0.0 && f <= MAX_FOCAL_PX;
    if !(ok(fx) && ok(fy)) {
        return Err(CalibError::Singular {
            path: path.to_path_buf(),
            key: key.to_string(),
            message: format!(
                "focal lengths fx = {fx}, fy = {fy} must be in (0, {MAX_FOCAL_PX}] px"
            ),
        });
    }
    Ok(())
}

/// A camera matrix must have positive finite focal lengths, a finite principal point and
/// last row `0 0 1`.
pub(crate) fn check_camera_matrix(
    path: &Path,
    key: &str,
    k: &Matrix3<f64>,
) -> Result<(), CalibError> {
    let singular = |message: String| CalibError::Singular {
        path: path.to_path_buf(),
        key: key.to_string(),
        message,
    };
    if k.iter().any(|v| !v.is_finite()) {
        return Err(singular("contains a non-finite value".into()));
    }
    check_focal(path, key, k[(0, 0)], k[(1, 1)])?;
    if k[(2, 0)] != 0.0 || k[(2, 1)] != 0.0 || k[(2, 2)] != 1.0 || k[(1, 0)] != 0.0 {
        return Err(singular("expected [fx s cx; 0 fy cy; 0 0 1]".into()));
    }
    Ok(())
}
