//! Rectification: Bouguet's method as OpenCV `stereoRectify` with `CALIB_ZERO_DISPARITY`
//! ([`stereo_rectify`]), undistort + rectify remap tables computed once per calibration
//! ([`RemapTable`], as `initUndistortRectifyMap`), and bilinear remapping ([`Rectifier`]).
//!
//! Invalid border: an output pixel whose source falls outside the raw image is set to 0
//! and marked 0 in the pair's validity mask (255 = valid). The engine invalidates every
//! disparity whose left pixel, or matched right pixel, is invalid, so the matcher's
//! output never uses invented pixels.

use std::sync::Arc;

use nalgebra::{Matrix3, Matrix3x4, Rotation3, Vector3};
use parallax_image::{GrayImage, Image};

use crate::calib::{Distortion, ImageSize, Rectification, RectifiedGeometry, StereoCalibration};
use crate::distortion::{distort, undistort, OPENCV_UNDISTORT_ITERATIONS};
use crate::error::StereoError;

/// `alpha` meaning "OpenCV's default scaling" (focal length = mean fy, no zoom).
pub const ALPHA_DEFAULT: f64 = -1.0;
/// Grid side OpenCV samples to find the valid (inner) and full (outer) rectangles.
const RECTANGLE_GRID: usize = 9;
/// Mask value of a valid pixel.
pub const MASK_VALID: u8 = 255;

/// Output of [`stereo_rectify`]: rotations, projections and the rectified geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct BouguetRectification {
    pub rectification: Rectification,
    pub geometry: RectifiedGeometry,
}

fn rect_err(message: impl Into<String>) -> StereoError {
    StereoError::Rectify(message.into())
}

/// Undistorts raw pixel `(u, v)` of camera `k`/`d`, rotates by `r` and projects with `p`
/// (OpenCV `undistortPoints(…, R, P)` with its 5 iterations).
fn undistort_to(
    k: &Matrix3<f64>,
    d: &Distortion,
    r: &Matrix3<f64>,
    p: &Matrix3<f64>,
    u: f64,
    v: f64,
) -> Option<(f64, f64)> {
    let y0 = (v - k[(1, 2)]) / k[(1, 1)];
    let x0 = (u - k[(0, 2)] - k[(0, 1)] * y0) / k[(0, 0)];
    let (x, y) = undistort(d, x0, y0, OPENCV_UNDISTORT_ITERATIONS)?;
    let q = p * r * Vector3::new(x, y, 1.0);
    (q.z > 0.0).then(|| (q.x / q.z, q.y / q.z))
}

/// Inner (all valid) and outer (all covered) rectangles `(x0, y0, x1, y1)` of the
/// rectified image, from a 9x9 grid as OpenCV's `getUndistortRectangles`.
fn rectangles(
    k: &Matrix3<f64>,
    d: &Distortion,
    r: &Matrix3<f64>,
    p: &Matrix3<f64>,
    size: ImageSize,
) -> Result<([f64; 4], [f64; 4]), StereoError> {
    let n = RECTANGLE_GRID;
    let mut inner = [f64::MIN, f64::MIN, f64::MAX, f64::MAX];
    let mut outer = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for gy in 0..n {
        for gx in 0..n {
            let u = gx as f64 * (size.width as f64 - 1.0) / (n - 1) as f64;
            let v = gy as f64 * (size.height as f64 - 1.0) / (n - 1) as f64;
            let (x, y) = undistort_to(k, d, r, p, u, v)
                .ok_or_else(|| rect_err("image corner projects behind the camera"))?;
            outer = [
                outer[0].min(x),
                outer[1].min(y),
                outer[2].max(x),
                outer[3].max(y),
            ];
            if gx == 0 {
                inner[0] = inner[0].max(x);
            }
            if gx == n - 1 {
                inner[2] = inner[2].min(x);
            }
            if gy == 0 {
                inner[1] = inner[1].max(y);
            }
            if gy == n - 1 {
                inner[3] = inner[3].min(y);
            }
        }
    }
    Ok((inner, outer))
}

/// Errors unless `alpha` is [`ALPHA_DEFAULT`] (-1) or in [0, 1] (NaN is rejected).
pub fn validate_alpha(alpha: f64) -> Result<(), StereoError> {
    if alpha == ALPHA_DEFAULT || (0.0..=1.0).contains(&alpha) {
        Ok(())
    } else {
        Err(StereoError::Param {
            name: "alpha",
            value: alpha.to_string(),
            allowed: "-1 (default) or a value in [0, 1]".into(),
        })
    }
}

/// Bouguet rectification of a calibrated pair, as OpenCV `stereoRectify` with
/// `CALIB_ZERO_DISPARITY` and the same output size: both image planes are rotated half
/// way toward each other, then so that the baseline is the x axis. `alpha` = -1 keeps
/// OpenCV's default scale, 0 zooms so that only valid pixels are seen, 1 keeps every
/// source pixel. Horizontal rigs only.
pub fn stereo_rectify(
    calib: &StereoCalibration,
    alpha: f64,
) -> Result<BouguetRectification, StereoError> {
    validate_alpha(alpha)?;
    let size = calib
        .image_size
        .ok_or_else(|| rect_err(format!("{}: image size unknown", calib.source)))?;
    let ext = calib.extrinsics.as_ref().ok_or_else(|| {
        rect_err(format!(
            "{}: no extrinsics (R, T) to rectify from",
            calib.source
        ))
    })?;
    // bounded: `from_matrix` iterates until convergence, which a bad matrix never reaches
    // (the calibration's validation already refused anything but a rotation)
    let om =
        Rotation3::from_matrix_eps(&ext.rotation, 1e-12, 100, Rotation3::identity()).scaled_axis();
    let r_half = Rotation3::new(-om * 0.5).into_inner();
    let t = r_half * ext.translation_m;
    if t.x.abs() <= t.y.abs() {
        return Err(rect_err(format!(
            "{}: vertical stereo rigs are not supported",
            calib.source
        )));
    }
    let c = t.x;
    let uu = Vector3::new(c.signum(), 0.0, 0.0);
    let ww = t.cross(&uu);
    let nw = ww.norm();
    let w_r = if nw > 0.0 {
        Rotation3::new(ww * ((c.abs() / t.norm()).acos() / nw)).into_inner()
    } else {
        Matrix3::identity()
    };
    let r1 = w_r * r_half.transpose();
    let r2 = w_r * r_half;
    let t_new = r2 * ext.translation_m;

    let mut f = (calib.left.fy_px() + calib.right.fy_px()) * 0.5;
    let cams = [(&calib.left, &r1), (&calib.right, &r2)];
    let (w, h) = (size.width as f64, size.height as f64);
    let centre = |f: f64| -> Result<(f64, f64), StereoError> {
        let a = Matrix3::new(f, 0.0, 0.0, 0.0, f, 0.0, 0.0, 0.0, 1.0);
        let (mut sx, mut sy) = (0.0, 0.0);
        for (cam, r) in cams {
            let (mut ax, mut ay) = (0.0, 0.0);
            for (u, v) in [
                (0.0, 0.0),
                (w - 1.0, 0.0),
                (0.0, h - 1.0),
                (w - 1.0, h - 1.0),
            ] {
                let (x, y) = undistort_to(&cam.k, &cam.distortion, r, &a, u, v)
                    .ok_or_else(|| rect_err("image corner projects behind the camera"))?;
                ax += x / 4.0;
                ay += y / 4.0;
            }
            sx += (w - 1.0) / 2.0 - ax;
            sy += (h - 1.0) / 2.0 - ay;
        }
        Ok((sx * 0.5, sy * 0.5))
    };
    let (cx, cy) = centre(f)?;
    if alpha >= 0.0 {
        let p = Matrix3::new(f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0);
        let (mut s0, mut s1) = (f64::MIN, f64::MAX);
        for (cam, r) in cams {
            let (inner, outer) = rectangles(&cam.k, &cam.distortion, r, &p, size)?;
            s0 = s0
                .max(cx / (cx - inner[0]))
                .max(cy / (cy - inner[1]))
                .max((w - 1.0 - cx) / (inner[2] - cx))
                .max((h - 1.0 - cy) / (inner[3] - cy));
            s1 = s1
                .min(cx / (cx - outer[0]))
                .min(cy / (cy - outer[1]))
                .min((w - 1.0 - cx) / (outer[2] - cx))
                .min((h - 1.0 - cy) / (outer[3] - cy));
        }
        f *= s0 * (1.0 - alpha) + s1 * alpha;
    }
    if !(f.is_finite() && f > 0.0) {
        return Err(rect_err(format!(
            "{}: rectified focal length {f} is not usable",
            calib.source
        )));
    }
    let p1 = Matrix3x4::new(f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0);
    let mut p2 = p1;
    p2[(0, 3)] = t_new.x * f;
    Ok(BouguetRectification {
        rectification: Rectification {
            r_left: r1,
            r_right: r2,
            p_left: p1,
            p_right: p2,
            size: Some(size),
        },
        geometry: RectifiedGeometry {
            width: size.width,
            height: size.height,
            f_px: f,
            fy_px: f,
            cx_px: cx,
            cy_px: cy,
            doffs_px: 0.0,
            baseline_m: -t_new.x,
        },
    })
}

/// For each rectified output pixel, where to sample the raw image (OpenCV's
/// `initUndistortRectifyMap` float maps). Non-finite = no source (behind the camera).
#[derive(Clone, Debug)]
pub struct RemapTable {
    pub map_x: Image<f32>,
    pub map_y: Image<f32>,
    /// Size of the raw image the map samples.
    pub source: ImageSize,
    /// Fixed-point form, built once (OpenCV's `convertMaps` to CV_16SC2 + interpolation
    /// table): per output pixel the raw index of its top-left tap (`NO_TAP` = invalid)...
    taps: Vec<u32>,
    /// ...and its position inside the 2x2 taps in 1/32 px, `fx | fy << 8` (0..=32 each).
    fracs: Vec<u16>,
    /// The validity mask of every remapped image (it depends on the map only).
    valid: Arc<Image<u8>>,
}

use crate::remap_simd::{self, NO_TAP};
/// Smallest rectified image (pixels) whose pair is remapped on two threads.
const PARALLEL_MIN_PIXELS: usize = 200_000;
/// Sub-pixel positions of the fixed-point maps: 1/32 px (OpenCV's INTER_TAB_SIZE).
const TAB: i64 = 32;

impl RemapTable {
    /// The map of one camera: rectified pixel → `(P[:, :3] R)^-1` → distort → raw pixel.
    pub fn new(
        k: &Matrix3<f64>,
        d: &Distortion,
        r: &Matrix3<f64>,
        p: &Matrix3x4<f64>,
        output: ImageSize,
        source: ImageSize,
    ) -> Result<Self, StereoError> {
        let kp: Matrix3<f64> = p.fixed_view::<3, 3>(0, 0) * r;
        let ir = kp
            .try_inverse()
            .ok_or_else(|| rect_err("rectified projection times rotation is singular"))?;
        let mut map_x = Image::new(output.width, output.height, f32::INFINITY);
        let mut map_y = Image::new(output.width, output.height, f32::INFINITY);
        for v in 0..output.height {
            for u in 0..output.width {
                let q = ir * Vector3::new(u as f64, v as f64, 1.0);
                if q.z <= 0.0 {
                    continue;
                }
                let (xd, yd) = distort(d, q.x / q.z, q.y / q.z);
                let sx = k[(0, 0)] * xd + k[(0, 1)] * yd + k[(0, 2)];
                let sy = k[(1, 1)] * yd + k[(1, 2)];
                map_x.set(u, v, sx as f32);
                map_y.set(u, v, sy as f32);
            }
        }
        let (taps, fracs) = fixed_point_maps(&map_x, &map_y, source);
        let valid = Arc::new(
            Image::from_vec(
                output.width,
                output.height,
                taps.iter()
                    .map(|&t| if t == NO_TAP { 0 } else { MASK_VALID })
                    .collect(),
            )
            .map_err(|e| rect_err(e.to_string()))?,
        );
        Ok(Self {
            map_x,
            map_y,
            source,
            taps,
            fracs,
            valid,
        })
    }

    /// Bilinear remap of `raw`; returns the image and its validity mask (255 valid).
    /// A pixel is valid when its source lies inside `[0, w-1] x [0, h-1]`. Integer
    /// arithmetic on the fixed-point maps: the weights are OpenCV's exactly (products of
    /// 1/32-px fractions, summing to 1024), so a pixel equals `cv2.remap`'s with the same
    /// maps converted to CV_16SC2.
    pub fn apply(&self, raw: &GrayImage) -> (GrayImage, Arc<Image<u8>>) {
        let mut out = GrayImage::new(0, 0, 0);
        let valid = self.apply_into(raw, &mut out);
        (out, valid)
    }

    /// [`RemapTable::apply`] into `out` (resized only when its size differs, so a reused
    /// image does not allocate); returns the validity mask.
    pub fn apply_into(&self, raw: &GrayImage, out: &mut GrayImage) -> Arc<Image<u8>> {
        let (w, h) = (self.map_x.width(), self.map_x.height());
        if out.width() != w || out.height() != h {
            *out = GrayImage::new(w, h, 0);
        }
        if raw.width() != self.source.width || raw.height() != self.source.height {
            // the caller checked the size; no pixel without a source
            out.data_mut().fill(0);
            return Arc::new(Image::new(w, h, 0u8));
        }
        // a tap is at most (sh-2)*sw + sw-2: all four of its pixels are inside
        remap_simd::remap(
            &self.taps,
            &self.fracs,
            raw.data(),
            raw.width(),
            out.data_mut(),
        );
        self.valid.clone()
    }
}

/// The fixed-point maps of float maps `map_x`, `map_y` over a `source`-sized raw image:
/// positions rounded to 1/32 px (ties to even, as OpenCV), a tap at the last row or
/// column moved one back with fraction 32 so the 2x2 taps stay inside.
fn fixed_point_maps(
    map_x: &Image<f32>,
    map_y: &Image<f32>,
    source: ImageSize,
) -> (Vec<u32>, Vec<u16>) {
    let (sw, sh) = (source.width as i64, source.height as i64);
    let mut taps = vec![NO_TAP; map_x.len()];
    let mut fracs = vec![0u16; map_x.len()];
    if sw < 2 || sh < 2 {
        return (taps, fracs);
    }
    let (max_x, max_y) = ((sw - 1) as f32, (sh - 1) as f32);
    for (k, (&sx, &sy)) in map_x.data().iter().zip(map_y.data()).enumerate() {
        if !(sx >= 0.0 && sy >= 0.0 && sx <= max_x && sy <= max_y) {
            continue;
        }
        let split = |v: f32, size: i64| {
            let q = (f64::from(v) * TAB as f64).round_ties_even() as i64;
            let (mut i, mut f) = (q.div_euclid(TAB), q.rem_euclid(TAB));
            if i >= size - 1 {
                (i, f) = (size - 2, TAB);
            }
            (i, f)
        };
        let ((x0, fx), (y0, fy)) = (split(sx, sw), split(sy, sh));
        taps[k] = (y0 * sw + x0) as u32;
        fracs[k] = (fx | fy << 8) as u16;
    }
    (taps, fracs)
}

/// A rectified pair with validity masks (`None` = every pixel valid).
#[derive(Clone, Debug)]
pub struct RectifiedPair {
    pub left: GrayImage,
    pub right: GrayImage,
    /// Shared with the rectifier: the masks depend on the calibration only.
    pub left_valid: Option<Arc<Image<u8>>>,
    pub right_valid: Option<Arc<Image<u8>>>,
}

/// Rectifies pairs of one calibration; maps are computed once in [`Rectifier::new`].
#[derive(Clone, Debug)]
pub struct Rectifier {
    maps: Option<[RemapTable; 2]>,
    calibration: StereoCalibration,
    rectified: StereoCalibration,
    /// Remap the two images at once, on rayon's pool (see [`Rectifier::set_parallel`]).
    parallel: bool,
}

impl Rectifier {
    /// Builds the rectifier: already rectified pairs need no maps; a pair with extrinsics
    /// is rectified by [`stereo_rectify`] with `alpha`; a pair with only a file-given
    /// rectification (ROS) uses it.
    pub fn new(calib: &StereoCalibration, alpha: f64) -> Result<Self, StereoError> {
        if calib.rectified {
            let geometry = calib
                .geometry()
                .ok_or_else(|| StereoError::NoGeometry(calib.source.clone()))?;
            return Ok(Self {
                maps: None,
                parallel: false,
                calibration: calib.clone(),
                rectified: StereoCalibration::from_geometry(&geometry, calib.source.clone()),
            });
        }
        if calib.extrinsics.is_some() {
            let b = stereo_rectify(calib, alpha)?;
            return Self::with_rectification(calib, &b.rectification, &b.geometry);
        }
        Self::from_file_rectification(calib)
    }

    /// Uses the rectification stored in the calibration file (OpenCV R1/R2/P1/P2, ROS R/P,
    /// KITTI R_rect/P_rect) instead of computing one.
    pub fn from_file_rectification(calib: &StereoCalibration) -> Result<Self, StereoError> {
        let r = calib.rectification.as_ref().ok_or_else(|| {
            rect_err(format!(
                "{}: has neither extrinsics nor a rectification",
                calib.source
            ))
        })?;
        let geometry = calib
            .geometry()
            .ok_or_else(|| StereoError::NoGeometry(calib.source.clone()))?;
        Self::with_rectification(calib, r, &geometry)
    }

    fn with_rectification(
        calib: &StereoCalibration,
        r: &Rectification,
        geometry: &RectifiedGeometry,
    ) -> Result<Self, StereoError> {
        let source = calib
            .image_size
            .ok_or_else(|| rect_err(format!("{}: image size unknown", calib.source)))?;
        let output = r.size.unwrap_or(source);
        let left = RemapTable::new(
            &calib.left.k,
            &calib.left.distortion,
            &r.r_left,
            &r.p_left,
            output,
            source,
        )?;
        let right = RemapTable::new(
            &calib.right.k,
            &calib.right.distortion,
            &r.r_right,
            &r.p_right,
            output,
            source,
        )?;
        let mut g = *geometry;
        g.width = output.width;
        g.height = output.height;
        Ok(Self {
            maps: Some([left, right]),
            parallel: false,
            calibration: calib.clone(),
            rectified: StereoCalibration::from_geometry(
                &g,
                format!("{} (rectified)", calib.source),
            ),
        })
    }

    /// The calibration this rectifier was built from.
    pub fn calibration(&self) -> &StereoCalibration {
        &self.calibration
    }

    /// The calibration of the rectified output (rectified = true).
    pub fn rectified_calibration(&self) -> &StereoCalibration {
        &self.rectified
    }

    /// Geometry (f, cx, cy, doffs, baseline) of the rectified output.
    pub fn geometry(&self) -> RectifiedGeometry {
        // `from_geometry` always yields a rectified calibration with a size.
        self.rectified.geometry().unwrap_or(RectifiedGeometry {
            width: 0,
            height: 0,
            f_px: 0.0,
            fy_px: 0.0,
            cx_px: 0.0,
            cy_px: 0.0,
            doffs_px: 0.0,
            baseline_m: 0.0,
        })
    }

    /// The remap tables (left, right); `None` for an already rectified calibration.
    pub fn maps(&self) -> Option<(&RemapTable, &RemapTable)> {
        self.maps.as_ref().map(|[l, r]| (l, r))
    }

    /// With `parallel`, the left and right images are remapped at the same time on two of
    /// rayon's threads (the engine sets it when it runs on more than one thread).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// `(a(), b())`, on two threads when [`Rectifier::set_parallel`] asked for it and the
    /// images are large enough to pay for handing one to another thread (measured: at
    /// 320x240 a frame took 0.50 ms on two threads against 0.21 ms on one).
    fn both<A: Send, B: Send>(
        &self,
        a: impl FnOnce() -> A + Send,
        b: impl FnOnce() -> B + Send,
    ) -> (A, B) {
        let pixels = self
            .maps
            .as_ref()
            .map_or(0, |[l, _]| l.map_x.width() * l.map_x.height());
        if self.parallel && pixels >= PARALLEL_MIN_PIXELS {
            // `a` stays on the calling thread (often not one of rayon's): only `b` is handed
            // over, one wake-up instead of the two of `rayon::join` from outside the pool.
            let mut b_out = None;
            let a_out = rayon::in_place_scope(|scope| {
                scope.spawn(|_| b_out = Some(b()));
                a()
            });
            match b_out {
                Some(b_out) => (a_out, b_out),
                // The scope waits for its spawn, which either set `b_out` or panicked (and
                // the panic then resumed here), so this arm is never taken.
                None => unreachable!("in_place_scope returned before its spawned job"),
            }
        } else {
            (a(), b())
        }
    }

    /// Rectifies a pair. Sizes must match the calibration.
    pub fn rectify(
        &self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<RectifiedPair, StereoError> {
        self.calibration
            .check_image_size(left.width(), left.height(), "left image")?;
        self.calibration
            .check_image_size(right.width(), right.height(), "right image")?;
        match &self.maps {
            None => Ok(RectifiedPair {
                left: left.clone(),
                right: right.clone(),
                left_valid: None,
                right_valid: None,
            }),
            Some([ml, mr]) => {
                let ((l, lv), (r, rv)) = self.both(|| ml.apply(left), || mr.apply(right));
                Ok(RectifiedPair {
                    left: l,
                    right: r,
                    left_valid: Some(lv),
                    right_valid: Some(rv),
                })
            }
        }
    }

    /// [`Rectifier::rectify`] into `out`, reusing its images (no allocation once they have
    /// the rectified size).
    pub fn rectify_into(
        &self,
        left: &GrayImage,
        right: &GrayImage,
        out: &mut RectifiedPair,
    ) -> Result<(), StereoError> {
        self.calibration
            .check_image_size(left.width(), left.height(), "left image")?;
        self.calibration
            .check_image_size(right.width(), right.height(), "right image")?;
        match &self.maps {
            None => {
                copy_into(left, &mut out.left);
                copy_into(right, &mut out.right);
                out.left_valid = None;
                out.right_valid = None;
            }
            Some([ml, mr]) => {
                let (ol, or) = (&mut out.left, &mut out.right);
                let (lv, rv) = self.both(|| ml.apply_into(left, ol), || mr.apply_into(right, or));
                out.left_valid = Some(lv);
                out.right_valid = Some(rv);
            }
        }
        Ok(())
    }
}

/// Copies `from` into `to`, reusing `to`'s pixels when the sizes agree.
pub(crate) fn copy_into(from: &GrayImage, to: &mut GrayImage) {
    if to.same_size(from) {
        to.data_mut().copy_from_slice(from.data());
    } else {
        *to = from.clone();
    }
}

impl Default for RectifiedPair {
    /// An empty pair, to be filled by [`Rectifier::rectify_into`].
    fn default() -> Self {
        Self {
            left: GrayImage::new(0, 0, 0),
            right: GrayImage::new(0, 0, 0),
            left_valid: None,
            right_valid: None,
        }
    }
}
