//! Finding the ground in a camera-frame cloud ([`fit_ground_plane`]): RANSAC over a
//! subsample, then a total-least-squares refit of the inliers. For rigs whose height and
//! tilt are not known (hand-held datasets); a robot with a fixed mount should pass its
//! measured height and tilt instead.

use parallax_geometry::GroundFromCamera;

use crate::TerrainError;

/// Options of [`fit_ground_plane`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFitParams {
    /// A point within this distance of the plane is an inlier, m.
    pub inlier_m: f32,
    /// RANSAC hypotheses.
    pub iterations: usize,
    /// Points examined at most (an even subsample of the valid points).
    pub max_samples: usize,
    /// The ground normal must be within this angle of the camera's "up" (−y), degrees.
    pub max_tilt_from_up_deg: f32,
}

impl Default for GroundFitParams {
    fn default() -> Self {
        Self {
            inlier_m: 0.05,
            iterations: 300,
            max_samples: 20_000,
            max_tilt_from_up_deg: 60.0,
        }
    }
}

/// Fewest valid points [`fit_ground_plane`] accepts.
pub const MIN_GROUND_POINTS: usize = 100;

/// Points more than this many inlier distances below a candidate plane count against it…
const BELOW_FACTOR: f64 = 3.0;
/// …with this weight each.
const BELOW_PENALTY: i64 = 2;

type Plane = ([f64; 3], f64);

fn plane_through(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<Plane> {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len.is_nan() || len <= 1e-12 {
        return None;
    }
    let n = n.map(|x| x / len);
    Some(orient_up(n, -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2])))
}

/// Flips the plane so the camera (origin) is on its positive side: distance > 0.
fn orient_up(n: [f64; 3], d: f64) -> Plane {
    if d < 0.0 {
        (n.map(|x| -x), -d)
    } else {
        (n, d)
    }
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix (cyclic Jacobi).
fn smallest_eigenvector(mut a: [[f64; 3]; 3]) -> [f64; 3] {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..32 {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-18 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = [0, 1, 2].map(|k| c * rp[k] - s * rq[k]);
            a[q] = [0, 1, 2].map(|k| s * rp[k] + c * rq[k]);
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let k = (0..3)
        .min_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))
        .unwrap_or(0);
    [v[0][k], v[1][k], v[2][k]]
}

/// The ground plane of a cloud in the camera optical frame (x right, y down, z forward):
/// the plane with most points within `inlier_m` whose normal is within
/// `max_tilt_from_up_deg` of "up", refitted to its inliers. Returns the transform to the
/// ground frame (height = the camera's distance to the plane; pitch and roll removed).
pub fn fit_ground_plane(
    points_camera: &[[f32; 3]],
    params: &GroundFitParams,
) -> Result<GroundFromCamera, TerrainError> {
    let valid: Vec<[f64; 3]> = points_camera
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .map(|p| p.map(f64::from))
        .collect();
    if valid.len() < MIN_GROUND_POINTS {
        return Err(TerrainError::InvalidParam {
            name: "cloud",
            value: valid.len() as f64,
            expected: "at least 100 valid points to find the ground",
        });
    }
    let stride = valid
        .len()
        .div_ceil(params.max_samples.max(MIN_GROUND_POINTS));
    let sample: Vec<[f64; 3]> = valid.iter().step_by(stride.max(1)).copied().collect();
    let tol = f64::from(params.inlier_m);
    let min_up = f64::from(params.max_tilt_from_up_deg).to_radians().cos();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    // Score: inliers minus BELOW_PENALTY × points clearly below the plane (the ground is
    // the lowest large surface; a slanted plane through obstacles has points under it).
    let score = |(n, d): Plane| {
        let (mut inliers, mut below) = (0i64, 0i64);
        for p in &sample {
            let h = n[0] * p[0] + n[1] * p[1] + n[2] * p[2] + d;
            if h.abs() <= tol {
                inliers += 1;
            } else if h < -BELOW_FACTOR * tol {
                below += 1;
            }
        }
        inliers - BELOW_PENALTY * below
    };
    let mut best: Option<(i64, Plane)> = None;
    for _ in 0..params.iterations {
        let (a, b, c) = (
            sample[next(sample.len())],
            sample[next(sample.len())],
            sample[next(sample.len())],
        );
        let Some(plane) = plane_through(a, b, c) else {
            continue;
        };
        // "Up" in the optical frame is −y.
        if -plane.0[1] < min_up {
            continue;
        }
        let support = score(plane);
        let better = match best {
            None => true,
            Some((s, _)) => support > s,
        };
        if better {
            best = Some((support, plane));
        }
    }
    let Some((_, (n0, d0))) = best else {
        return Err(TerrainError::InvalidParam {
            name: "cloud",
            value: sample.len() as f64,
            expected: "a cloud with a ground plane below the camera",
        });
    };
    // Total least squares over the inliers.
    let inliers: Vec<&[f64; 3]> = sample
        .iter()
        .filter(|p| (n0[0] * p[0] + n0[1] * p[1] + n0[2] * p[2] + d0).abs() <= tol)
        .collect();
    let m = inliers.len() as f64;
    let mean = [0, 1, 2].map(|k| inliers.iter().map(|p| p[k]).sum::<f64>() / m);
    let mut cov = [[0.0; 3]; 3];
    for p in &inliers {
        let q = [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]];
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += q[i] * q[j] / m;
            }
        }
    }
    let mut n = smallest_eigenvector(cov);
    if n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] < 0.0 {
        n = n.map(|x| -x);
    }
    let d = -(n[0] * mean[0] + n[1] * mean[1] + n[2] * mean[2]);
    let (n, d) = orient_up(n, d);
    Ok(GroundFromCamera::from_ground_plane(
        n.map(|x| x as f32),
        d as f32,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_height_and_tilt_of_a_floor_with_clutter() {
        let truth = GroundFromCamera::from_height_tilt(1.2, 17.0).unwrap();
        // Camera-frame points: invert the transform (R is orthonormal: p_c = Rᵀ (g − t)).
        let r = truth.rotation().map(|row| row.map(|v| v as f32));
        let h = truth.camera_height_m() as f32;
        let to_camera = |g: [f32; 3]| {
            let q = [g[0], g[1], g[2] - h];
            [0, 1, 2].map(|k| r[0][k] * q[0] + r[1][k] * q[1] + r[2][k] * q[2])
        };
        let mut pts = Vec::new();
        for j in 0..60 {
            for i in 0..40 {
                let (x, y) = (i as f32 * 0.1 - 2.0, j as f32 * 0.1 + 1.0);
                // 30 % of the points are on boxes 0.3-0.6 m tall.
                let z = if (i + j) % 10 < 3 {
                    0.3 + (i % 4) as f32 * 0.1
                } else {
                    0.0
                };
                pts.push(to_camera([x, y, z]));
            }
        }
        let fit = fit_ground_plane(&pts, &GroundFitParams::default()).unwrap();
        assert!((fit.camera_height_m() - 1.2).abs() < 1e-3, "{fit:?}");
        assert!((fit.tilt_deg() - 17.0).abs() < 0.05, "{}", fit.tilt_deg());
        let g = fit.apply_f32(to_camera([0.5, 3.0, 0.0]));
        assert!(g[2].abs() < 1e-3 && (g[1] - 3.0).abs() < 1e-3, "{g:?}");
        assert!(fit_ground_plane(&pts[..10], &GroundFitParams::default()).is_err());
    }
}
