//! Bundle adjustment: a dense Levenberg-Marquardt over shared ("global") parameters and
//! six pose parameters per view, with central-difference Jacobians computed per view
//! block (a view's residuals depend only on the globals and its own pose), normal
//! equations accumulated block by block, Marquardt's diagonal scaling and Cholesky
//! steps. The problems are small (≤ ~30 globals, 6 per view, a few thousand residuals),
//! so a dense solve is exact and fast; it keeps the parameter masks (fixed terms) and the
//! projection — parallax-stereo's own distortion model — in one place.
//!
//! [`calibrate_mono`] refines fx, fy, cx, cy, the distortion and the board poses of one
//! camera from the closed-form start ([`crate::zhang`]); [`calibrate_stereo`] then refines
//! both cameras, the right-from-left pose (R, T) and the left board poses together,
//! minimising the reprojection error in both images.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use parallax_stereo::distortion::distort;
use parallax_stereo::{Distortion, DistortionModel};

use crate::error::CalibrateError;
use crate::zhang::{focal_from_homographies, homography, pose_from_homography};

/// A camera: pinhole (no skew) and distortion, the parameter vector of the optimisation
/// `[fx, fy, cx, cy, d0, d1, …]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion: Distortion,
}

impl Camera {
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    fn params(&self) -> Vec<f64> {
        let mut p = vec![self.fx, self.fy, self.cx, self.cy];
        p.extend_from_slice(&self.distortion.coeffs);
        p
    }

    fn from_params(model: DistortionModel, p: &[f64]) -> Self {
        Self {
            fx: p[0],
            fy: p[1],
            cx: p[2],
            cy: p[3],
            distortion: Distortion {
                model,
                coeffs: p[4..].to_vec(),
            },
        }
    }

    /// Projects a point of the camera frame; `None` behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 2]> {
        if p.z <= 1e-12 {
            return None;
        }
        let (xd, yd) = distort(&self.distortion, p.x / p.z, p.y / p.z);
        Some([self.fx * xd + self.cx, self.fy * yd + self.cy])
    }
}

/// Number of distortion coefficients the model is calibrated with (plumb_bob: k1 k2 p1
/// p2 k3; rational: k1 k2 p1 p2 k3 k4 k5 k6; equidistant: k1..k4).
pub fn coefficient_count(model: DistortionModel) -> usize {
    match model {
        DistortionModel::None => 0,
        DistortionModel::PlumbBob => 5,
        DistortionModel::RationalPolynomial => 8,
        DistortionModel::Equidistant => 4,
    }
}

/// A board pose: `x_cam = R(rvec) X + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rvec: Vector3<f64>,
    pub t: Vector3<f64>,
}

impl Pose {
    fn from_slice(p: &[f64]) -> Self {
        Self {
            rvec: Vector3::new(p[0], p[1], p[2]),
            t: Vector3::new(p[3], p[4], p[5]),
        }
    }
    fn to_vec(self) -> [f64; 6] {
        [
            self.rvec.x,
            self.rvec.y,
            self.rvec.z,
            self.t.x,
            self.t.y,
            self.t.z,
        ]
    }
    pub fn rotation(&self) -> Matrix3<f64> {
        Rotation3::new(self.rvec).into_inner()
    }
}

/// Residuals `projected − observed` of one view under a camera and pose (a point behind
/// the camera gets a large residual so the solver backs off).
fn view_residuals(
    cam: &Camera,
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    object: &[[f64; 3]],
    image: &[[f64; 2]],
    out: &mut Vec<f64>,
) {
    for (o, i) in object.iter().zip(image) {
        let p = r * Vector3::new(o[0], o[1], o[2]) + t;
        match cam.project(&p) {
            Some(q) if q[0].is_finite() && q[1].is_finite() => {
                out.push(q[0] - i[0]);
                out.push(q[1] - i[1]);
            }
            _ => {
                out.push(1e6);
                out.push(1e6);
            }
        }
    }
}

/// The least-squares problem: globals, then 6 parameters per view.
trait Problem: Sync {
    fn n_global(&self) -> usize;
    fn n_views(&self) -> usize;
    fn residuals(&self, global: &[f64], local: &[f64], view: usize, out: &mut Vec<f64>);
}

/// Levenberg-Marquardt on `x = [globals, view 0 (6), view 1 (6), …]`; globals with
/// `free[i] == false` stay fixed. Returns the final sum of squared residuals.
fn levenberg_marquardt(
    problem: &dyn Problem,
    x: &mut [f64],
    free: &[bool],
    max_iterations: usize,
) -> Result<f64, CalibrateError> {
    let ng = problem.n_global();
    let nv = problem.n_views();
    let gidx: Vec<usize> = (0..ng).filter(|&i| free[i]).collect();
    let nfree_g = gidx.len();
    let n = nfree_g + 6 * nv;
    let cost = |x: &[f64]| -> f64 {
        let mut s = 0.0;
        let mut r = Vec::new();
        for v in 0..nv {
            r.clear();
            problem.residuals(&x[..ng], &x[ng + 6 * v..ng + 6 * v + 6], v, &mut r);
            s += r.iter().map(|e| e * e).sum::<f64>();
        }
        s
    };
    let mut current = cost(x);
    if !current.is_finite() {
        return Err(CalibrateError::Solve("non-finite start".into()));
    }
    let mut lambda = 1e-3;
    for _ in 0..max_iterations {
        // normal equations, block by block
        let mut jtj = DMatrix::<f64>::zeros(n, n);
        let mut jtr = DVector::<f64>::zeros(n);
        let blocks: Vec<(DMatrix<f64>, Vec<f64>)> = {
            use rayon::prelude::*;
            (0..nv)
                .into_par_iter()
                .map(|v| {
                    let mut g = x[..ng].to_vec();
                    let mut l = x[ng + 6 * v..ng + 6 * v + 6].to_vec();
                    let mut r0 = Vec::new();
                    problem.residuals(&g, &l, v, &mut r0);
                    let m = r0.len();
                    let mut j = DMatrix::<f64>::zeros(m, nfree_g + 6);
                    let (mut rp, mut rm) = (Vec::with_capacity(m), Vec::with_capacity(m));
                    for (c, &gi) in gidx.iter().enumerate() {
                        let h = 1e-6 * g[gi].abs().max(1e-3);
                        let keep = g[gi];
                        g[gi] = keep + h;
                        rp.clear();
                        problem.residuals(&g, &l, v, &mut rp);
                        g[gi] = keep - h;
                        rm.clear();
                        problem.residuals(&g, &l, v, &mut rm);
                        g[gi] = keep;
                        for k in 0..m {
                            j[(k, c)] = (rp[k] - rm[k]) / (2.0 * h);
                        }
                    }
                    for c in 0..6 {
                        let h = 1e-7 * l[c].abs().max(1e-2);
                        let keep = l[c];
                        l[c] = keep + h;
                        rp.clear();
                        problem.residuals(&g, &l, v, &mut rp);
                        l[c] = keep - h;
                        rm.clear();
                        problem.residuals(&g, &l, v, &mut rm);
                        l[c] = keep;
                        for k in 0..m {
                            j[(k, nfree_g + c)] = (rp[k] - rm[k]) / (2.0 * h);
                        }
                    }
                    (j, r0)
                })
                .collect()
        };
        for (v, (j, r)) in blocks.iter().enumerate() {
            let r = DVector::from_column_slice(r);
            let jt = j.transpose();
            let a = &jt * j;
            let b = &jt * r;
            let map = |c: usize| {
                if c < nfree_g {
                    c
                } else {
                    nfree_g + 6 * v + (c - nfree_g)
                }
            };
            for c1 in 0..nfree_g + 6 {
                jtr[map(c1)] += b[c1];
                for c2 in 0..nfree_g + 6 {
                    jtj[(map(c1), map(c2))] += a[(c1, c2)];
                }
            }
        }
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&jtr));
            let mut trial = x.to_vec();
            for (c, &gi) in gidx.iter().enumerate() {
                trial[gi] += delta[c];
            }
            for k in 0..6 * nv {
                trial[ng + k] += delta[nfree_g + k];
            }
            let c = cost(&trial);
            if c.is_finite() && c < current {
                let rel = (current - c) / current.max(1e-300);
                x.copy_from_slice(&trial);
                current = c;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                if rel < 1e-12 {
                    return Ok(current);
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok(current)
}

struct MonoProblem<'a> {
    model: DistortionModel,
    object: &'a [[f64; 3]],
    views: &'a [Vec<[f64; 2]>],
}

impl Problem for MonoProblem<'_> {
    fn n_global(&self) -> usize {
        4 + coefficient_count(self.model)
    }
    fn n_views(&self) -> usize {
        self.views.len()
    }
    fn residuals(&self, global: &[f64], local: &[f64], view: usize, out: &mut Vec<f64>) {
        let cam = Camera::from_params(self.model, global);
        let pose = Pose::from_slice(local);
        view_residuals(
            &cam,
            &pose.rotation(),
            &pose.t,
            self.object,
            &self.views[view],
            out,
        );
    }
}

/// One camera calibrated from its views.
#[derive(Clone, Debug)]
pub struct MonoCalibration {
    pub camera: Camera,
    pub poses: Vec<Pose>,
    pub rms_px: f64,
}

/// Calibrates one camera: closed-form start, then LM over all intrinsics, the distortion
/// of `model` (except the coefficients at the indices `fixed`, held at 0, e.g. `[4]` for
/// OpenCV's CALIB_FIX_K3) and the poses.
pub fn calibrate_mono(
    object: &[[f64; 3]],
    views: &[Vec<[f64; 2]>],
    width: usize,
    height: usize,
    model: DistortionModel,
    fixed: &[usize],
) -> Result<MonoCalibration, CalibrateError> {
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let hs = views
        .iter()
        .map(|v| homography(object, v))
        .collect::<Result<Vec<_>, _>>()?;
    let (fx, fy) = focal_from_homographies(&hs, cx, cy)?;
    let cam = Camera {
        fx,
        fy,
        cx,
        cy,
        distortion: Distortion {
            model,
            coeffs: vec![0.0; coefficient_count(model)],
        },
    };
    let k = cam.k();
    let mut x = cam.params();
    let ng = x.len();
    for h in &hs {
        let (rvec, t) = pose_from_homography(&k, h)
            .ok_or_else(|| CalibrateError::Solve("a view's pose from its homography".into()))?;
        x.extend_from_slice(&Pose { rvec, t }.to_vec());
    }
    let problem = MonoProblem {
        model,
        object,
        views,
    };
    // first the pinhole and the poses, then everything
    let mut free = vec![true; ng];
    for f in free.iter_mut().skip(4) {
        *f = false;
    }
    levenberg_marquardt(&problem, &mut x, &free, 30)?;
    let mut free = vec![true; ng];
    for &i in fixed {
        if let Some(f) = free.get_mut(4 + i) {
            *f = false;
        }
    }
    let sse = levenberg_marquardt(&problem, &mut x, &free, 200)?;
    let n_obs = views.iter().map(|v| v.len()).sum::<usize>();
    let camera = Camera::from_params(model, &x[..ng]);
    check_camera(&camera)?;
    Ok(MonoCalibration {
        camera,
        poses: (0..views.len())
            .map(|v| Pose::from_slice(&x[ng + 6 * v..ng + 6 * v + 6]))
            .collect(),
        rms_px: (sse / n_obs.max(1) as f64).sqrt(),
    })
}

fn check_camera(c: &Camera) -> Result<(), CalibrateError> {
    let ok = [c.fx, c.fy, c.cx, c.cy]
        .iter()
        .chain(&c.distortion.coeffs)
        .all(|v| v.is_finite())
        && c.fx > 0.0
        && c.fy > 0.0;
    if ok {
        Ok(())
    } else {
        Err(CalibrateError::Solve(format!(
            "unusable camera (fx {}, fy {}, cx {}, cy {})",
            c.fx, c.fy, c.cx, c.cy
        )))
    }
}

struct StereoProblem<'a> {
    model: DistortionModel,
    object: &'a [[f64; 3]],
    left: &'a [Vec<[f64; 2]>],
    right: &'a [Vec<[f64; 2]>],
}

impl StereoProblem<'_> {
    fn nc(&self) -> usize {
        4 + coefficient_count(self.model)
    }
}

impl Problem for StereoProblem<'_> {
    fn n_global(&self) -> usize {
        2 * self.nc() + 6
    }
    fn n_views(&self) -> usize {
        self.left.len()
    }
    fn residuals(&self, global: &[f64], local: &[f64], view: usize, out: &mut Vec<f64>) {
        let nc = self.nc();
        let cl = Camera::from_params(self.model, &global[..nc]);
        let cr = Camera::from_params(self.model, &global[nc..2 * nc]);
        let rel = Pose::from_slice(&global[2 * nc..2 * nc + 6]);
        let pose = Pose::from_slice(local);
        let rl = pose.rotation();
        view_residuals(&cl, &rl, &pose.t, self.object, &self.left[view], out);
        let rr = rel.rotation();
        let r = rr * rl;
        let t = rr * pose.t + rel.t;
        view_residuals(&cr, &r, &t, self.object, &self.right[view], out);
    }
}

/// Per-view residuals of a stereo calibration (px; `[dx, dy]` per corner).
#[derive(Clone, Debug)]
pub struct ViewResiduals {
    pub left: Vec<[f64; 2]>,
    pub right: Vec<[f64; 2]>,
}

impl ViewResiduals {
    pub fn rms_px(&self) -> f64 {
        rms(self.left.iter().chain(&self.right))
    }
    pub fn rms_left_px(&self) -> f64 {
        rms(self.left.iter())
    }
    pub fn rms_right_px(&self) -> f64 {
        rms(self.right.iter())
    }
}

fn rms<'a>(e: impl Iterator<Item = &'a [f64; 2]>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for d in e {
        s += d[0] * d[0] + d[1] * d[1];
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// A calibrated rig.
#[derive(Clone, Debug)]
pub struct StereoSolution {
    pub left: Camera,
    pub right: Camera,
    /// Right-from-left: `x_r = R x_l + T` (T in the unit of the object points).
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
    /// RMS over every corner of both images, px (OpenCV's `stereoCalibrate` value).
    pub rms_px: f64,
    pub mono_rms_px: [f64; 2],
    pub views: Vec<ViewResiduals>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Calibrates a rig: each camera alone, then everything together (the distortion
/// coefficients at the indices `fixed` held at 0 in both cameras).
pub fn calibrate_stereo(
    object: &[[f64; 3]],
    left: &[Vec<[f64; 2]>],
    right: &[Vec<[f64; 2]>],
    width: usize,
    height: usize,
    model: DistortionModel,
    fixed: &[usize],
) -> Result<StereoSolution, CalibrateError> {
    if let Some(&bad) = fixed.iter().find(|&&i| i >= coefficient_count(model)) {
        return Err(CalibrateError::Solve(format!(
            "coefficient {bad} to fix does not exist in {} ({} coefficients)",
            model.ros_name(),
            coefficient_count(model)
        )));
    }
    if left.len() != right.len() {
        return Err(CalibrateError::Solve(
            "left and right view counts differ".into(),
        ));
    }
    let ml = calibrate_mono(object, left, width, height, model, fixed)?;
    let mr = calibrate_mono(object, right, width, height, model, fixed)?;
    // the relative pose: the median over the views (as OpenCV's start)
    let mut comps: [Vec<f64>; 6] = Default::default();
    for (pl, pr) in ml.poses.iter().zip(&mr.poses) {
        let r = pr.rotation() * pl.rotation().transpose();
        let t = pr.t - r * pl.t;
        let om = Rotation3::from_matrix_eps(&r, 1e-12, 100, Rotation3::identity()).scaled_axis();
        for (k, v) in [om.x, om.y, om.z, t.x, t.y, t.z].into_iter().enumerate() {
            comps[k].push(v);
        }
    }
    let rel: Vec<f64> = comps.into_iter().map(median).collect();
    let mut x = ml.camera.params();
    x.extend(mr.camera.params());
    x.extend_from_slice(&rel);
    let ng = x.len();
    for p in &ml.poses {
        x.extend_from_slice(&p.to_vec());
    }
    let problem = StereoProblem {
        model,
        object,
        left,
        right,
    };
    let nc = 4 + coefficient_count(model);
    let mut free = vec![true; ng];
    for &i in fixed {
        free[4 + i] = false;
        free[nc + 4 + i] = false;
    }
    levenberg_marquardt(&problem, &mut x, &free, 200)?;
    let cl = Camera::from_params(model, &x[..nc]);
    let cr = Camera::from_params(model, &x[nc..2 * nc]);
    check_camera(&cl)?;
    check_camera(&cr)?;
    let relp = Pose::from_slice(&x[2 * nc..2 * nc + 6]);
    let mut views = Vec::with_capacity(left.len());
    for v in 0..left.len() {
        let mut r = Vec::new();
        problem.residuals(&x[..ng], &x[ng + 6 * v..ng + 6 * v + 6], v, &mut r);
        let pairs: Vec<[f64; 2]> = r.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let (l, rr) = pairs.split_at(left[v].len());
        views.push(ViewResiduals {
            left: l.to_vec(),
            right: rr.to_vec(),
        });
    }
    let rms_px = rms(views.iter().flat_map(|v| v.left.iter().chain(&v.right)));
    if !rms_px.is_finite() || relp.t.iter().any(|v| !v.is_finite()) {
        return Err(CalibrateError::Solve("non-finite result".into()));
    }
    Ok(StereoSolution {
        left: cl,
        right: cr,
        rotation: relp.rotation(),
        translation: relp.t,
        rms_px,
        mono_rms_px: [ml.rms_px, mr.rms_px],
        views,
    })
}
