//! The goodness formulas (GESTALT / Morphin, normalised as `grid_map` does): a
//! least-squares plane over the patch gives slope and roughness, the patch's height range
//! gives the step; each becomes a hazard against the robot's limit and the worst wins.
//! See the crate README for the equations.

use crate::integral::Moments;
use crate::TerrainParams;

/// A patch whose x-y spread has `det(C) / (tr(C)/2)² <` this (C the 2×2 covariance of the
/// point positions) is too close to a line to fix a plane: the minor axis of its
/// footprint is under ~5 % of the major one.
pub const PLANE_DEGENERACY: f64 = 1e-2;
/// Fewest points that fix a plane.
pub const MIN_PLANE_POINTS: f64 = 3.0;

/// The plane fitted over a patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneFit {
    /// Tilt of the plane normal from vertical, degrees: atan(|∇z|).
    pub slope_deg: f32,
    /// RMS residual of the fit, m: sqrt(SSE / n).
    pub roughness_m: f32,
}

/// Fits z = a + b·X + c·Y to the patch moments (X, Y in cell units of `cell_m`).
/// `None` when the points are too few or too close to a line (see [`PLANE_DEGENERACY`]).
pub(crate) fn fit_plane(m: &Moments, cell_m: f64) -> Option<PlaneFit> {
    let n = m[0];
    if n < MIN_PLANE_POINTS {
        return None;
    }
    let inv_n = 1.0 / n;
    let (mx, my, mz) = (m[1] * inv_n, m[2] * inv_n, m[3] * inv_n);
    let cxx = m[4] * inv_n - mx * mx;
    let cxy = m[5] * inv_n - mx * my;
    let cyy = m[6] * inv_n - my * my;
    let cxz = m[7] * inv_n - mx * mz;
    let cyz = m[8] * inv_n - my * mz;
    let czz = m[9] * inv_n - mz * mz;
    let det = cxx * cyy - cxy * cxy;
    let half_trace = 0.5 * (cxx + cyy);
    if det.is_nan() || det <= 0.0 || det <= PLANE_DEGENERACY * half_trace * half_trace {
        return None;
    }
    let inv_det = 1.0 / det;
    let b = (cyy * cxz - cxy * cyz) * inv_det;
    let c = (cxx * cyz - cxy * cxz) * inv_det;
    let residual_var = (czz - b * cxz - c * cyz).max(0.0);
    let gradient = (b * b + c * c).sqrt() / cell_m;
    Some(PlaneFit {
        slope_deg: gradient.atan().to_degrees() as f32,
        roughness_m: residual_var.sqrt() as f32,
    })
}

/// A hazard in [0, 1]: `clamp(value / critical, 0, 1)` (so `1 − hazard` is `grid_map`'s
/// `1 − x/critical`). NaN stays NaN.
pub fn hazard(value: f32, critical: f32) -> f32 {
    if value.is_nan() {
        f32::NAN
    } else {
        (value / critical).clamp(0.0, 1.0)
    }
}

/// Goodness of a cell: `1 − max(h_slope, h_roughness, h_step)`, the worst hazard wins.
/// With no plane (`fit == None`) the cell is unknown (NaN) unless its step alone is
/// critical, in which case it is 0.
pub fn goodness(fit: Option<PlaneFit>, step_m: f32, params: &TerrainParams) -> f32 {
    let h_step = hazard(step_m, params.max_step_m);
    match fit {
        Some(f) => {
            let h_slope = hazard(f.slope_deg, params.max_slope_deg);
            let h_rough = hazard(f.roughness_m, params.max_roughness_m);
            1.0 - h_slope.max(h_rough).max(h_step)
        }
        None if h_step >= 1.0 => 0.0,
        None => f32::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(points: &[[f64; 3]]) -> Moments {
        let mut m = [0.0; 10];
        for &[x, y, z] in points {
            let v = [1.0, x, y, z, x * x, x * y, y * y, x * z, y * z, z * z];
            for k in 0..10 {
                m[k] += v[k];
            }
        }
        m
    }

    #[test]
    fn plane_fit_recovers_slope_and_zero_roughness() {
        // z rises 0.5 m per metre along y (26.57°), cells of 0.25 m.
        let cell = 0.25;
        let pts: Vec<[f64; 3]> = (0..25)
            .map(|i| {
                let (x, y) = ((i % 5) as f64 + 40.0, (i / 5) as f64 + 70.0);
                [x, y, 0.5 * y * cell + 3.0]
            })
            .collect();
        let fit = fit_plane(&moments(&pts), cell).unwrap();
        assert!((fit.slope_deg - 26.565).abs() < 1e-3, "{fit:?}");
        assert!(fit.roughness_m < 1e-5, "{fit:?}");
    }

    #[test]
    fn collinear_points_fix_no_plane() {
        let pts: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 3.0, 0.1 * i as f64]).collect();
        assert_eq!(fit_plane(&moments(&pts), 0.125), None);
    }

    #[test]
    fn worst_hazard_wins() {
        let p = TerrainParams::default();
        let fit = PlaneFit {
            slope_deg: p.max_slope_deg * 0.25,
            roughness_m: p.max_roughness_m * 0.5,
        };
        assert!((goodness(Some(fit), p.max_step_m * 0.1, &p) - 0.5).abs() < 1e-6);
        assert_eq!(goodness(Some(fit), p.max_step_m * 3.0, &p), 0.0);
        assert!(goodness(None, 0.0, &p).is_nan());
        assert_eq!(goodness(None, p.max_step_m, &p), 0.0);
    }
}
