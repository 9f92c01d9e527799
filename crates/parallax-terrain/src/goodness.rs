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

/// The standard deviation of a least-squares gradient over the patch per unit σ of the
/// heights, in 1/cell: with N equally weighted samples whose positions (cell units) have
/// covariance C, each gradient component has variance σ²·(C⁻¹)ᵢᵢ/N; this is the RMS of
/// the two, √(tr(C⁻¹)/(2N)). A full 5 × 5 patch of cell centres gives 1/√50; fewer or
/// more clustered samples give more. `None` when no plane fits (see [`fit_plane`]).
pub(crate) fn gradient_sigma_per_height(m: &Moments) -> Option<f64> {
    let n = m[0];
    if n < MIN_PLANE_POINTS {
        return None;
    }
    let (mx, my) = (m[1] / n, m[2] / n);
    let cxx = m[4] / n - mx * mx;
    let cxy = m[5] / n - mx * my;
    let cyy = m[6] / n - my * my;
    let det = cxx * cyy - cxy * cxy;
    let half_trace = 0.5 * (cxx + cyy);
    if det.is_nan() || det <= 0.0 || det <= PLANE_DEGENERACY * half_trace * half_trace {
        return None;
    }
    Some((half_trace / det / n).sqrt())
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
/// critical, in which case it is 0. The same as [`goodness_with_margins`] with no margins.
pub fn goodness(fit: Option<PlaneFit>, step_m: f32, params: &TerrainParams) -> f32 {
    goodness_with_margins(fit, step_m, &Margins::default(), params)
}

/// The uncertainty margins k·σ of a patch's statistics (0 = certain).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Margins {
    /// k·σ of the step, m: the step surely there is `step − step_m`.
    pub step_m: f32,
    /// How much larger the step may be within its uncertainty, m (0: `step_m`).
    pub step_up_m: f32,
    /// k·σ of the slope, degrees.
    pub slope_deg: f32,
    /// k·σ of the roughness, m.
    pub roughness_m: f32,
}

impl Margins {
    /// The margins of a patch of `side` cells of `cell_m` whose cell mean heights have
    /// standard deviation up to `sigma_m`, at slope `slope_deg`, with `k` sigmas:
    /// - step (max − min of two heights): σ_step = √2·σ;
    /// - slope: the least-squares gradient over N = side² cells spread uniformly over
    ///   L = side·cell_m has σ_g = σ·√12/(L·√N), and d(atan g)/dg = cos²(slope);
    /// - roughness (RMS residual, which noise inflates by about σ): σ.
    pub fn from_height_sigma(
        sigma_m: f32,
        side: usize,
        cell_m: f32,
        slope_deg: f32,
        k: f32,
    ) -> Self {
        if !(sigma_m > 0.0 && k > 0.0) {
            return Self::default();
        }
        let (s, n) = (side.max(1) as f32, (side.max(1) * side.max(1)) as f32);
        let sigma_gradient = sigma_m * 12f32.sqrt() / (s * cell_m * n.sqrt());
        let cos = if slope_deg.is_finite() {
            slope_deg.to_radians().cos()
        } else {
            1.0
        };
        Self {
            step_m: k * std::f32::consts::SQRT_2 * sigma_m,
            step_up_m: 0.0,
            slope_deg: k * (sigma_gradient * cos * cos).to_degrees(),
            roughness_m: k * sigma_m,
        }
    }
}

impl Margins {
    /// These margins with the slope's taken from the fit's own design: k·σ_g·cos²(slope)
    /// with σ_g = σ·`per_height`/cell_m (see [`gradient_sigma_per_height`]).
    pub(crate) fn with_fitted_slope(
        self,
        sigma_m: f32,
        per_height: Option<f64>,
        cell_m: f32,
        slope_deg: f32,
        k: f32,
    ) -> Self {
        let Some(g) = per_height else { return self };
        if !(sigma_m > 0.0 && k > 0.0) {
            return self;
        }
        let cos = if slope_deg.is_finite() {
            slope_deg.to_radians().cos()
        } else {
            1.0
        };
        let sigma_gradient = f64::from(sigma_m) * g / f64::from(cell_m);
        Self {
            slope_deg: k * (sigma_gradient as f32 * cos * cos).to_degrees(),
            ..self
        }
    }
}

/// Goodness with uncertainty: step and slope enter their hazards at `value − margin`
/// (roughness at `√(r² − m²)`: noise adds to an RMS residual in quadrature), so a cell
/// is unsafe only when a statistic exceeds its unsafe level by more than its own
/// uncertainty: `goodness = 1 − max_s clamp((v_s − m_s)/c_s, 0, 1)`. A cell that is not
/// unsafe so, but where the step or slope could be unsafe within its margin
/// (`v_s + m_s` past the unsafe level) while its margin is at least
/// `undecided_fraction · c_s`, is **unknown** (NaN): too uncertain to decide.
pub fn goodness_with_margins(
    fit: Option<PlaneFit>,
    step_m: f32,
    margins: &Margins,
    params: &TerrainParams,
) -> f32 {
    // Unsafe when the hazard exceeds this (goodness below unsafe_below).
    let unsafe_hazard = 1.0 - params.unsafe_below;
    let frac = params.undecided_fraction;
    let term = |v: f32, down: f32, up: f32, c: f32| {
        let h = hazard(v - down, c);
        let undecided = down.max(up) >= frac * c && hazard(v + up, c) > unsafe_hazard;
        (h, undecided)
    };
    let step_up = if margins.step_up_m > 0.0 {
        margins.step_up_m
    } else {
        margins.step_m
    };
    let (h_step, u_step) = term(step_m, margins.step_m, step_up, params.max_step_m);
    let (worst, undecided) = match fit {
        Some(f) => {
            let m = margins.slope_deg;
            let (h_slope, u_slope) = term(f.slope_deg, m, m, params.max_slope_deg);
            // Noise adds to the RMS residual in quadrature, and the residual is measured
            // from the points themselves: the margin is removed in quadrature and never
            // leaves a cell undecided.
            let (r, m) = (f.roughness_m, margins.roughness_m);
            let h_rough = hazard((r * r - m * m).max(0.0).sqrt(), params.max_roughness_m);
            (h_slope.max(h_rough).max(h_step), u_step || u_slope)
        }
        None if h_step >= 1.0 => return 0.0,
        None => return f32::NAN,
    };
    if worst.is_nan() || (undecided && worst <= unsafe_hazard) {
        return f32::NAN;
    }
    1.0 - worst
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
    fn gradient_sigma_grows_as_the_known_cells_get_fewer() {
        let full: Vec<[f64; 3]> = (0..25)
            .map(|i| [(i % 5) as f64 + 10.0, (i / 5) as f64 + 20.0, 0.0])
            .collect();
        let g = gradient_sigma_per_height(&moments(&full)).unwrap();
        assert!((g - 1.0 / 50f64.sqrt()).abs() < 1e-9, "{g}");
        // Three cells in an L: C = diag-ish with spread 2/9, N = 3.
        let three = [[10.0, 20.0, 0.0], [11.0, 20.0, 0.0], [10.0, 21.0, 0.0]];
        let g3 = gradient_sigma_per_height(&moments(&three)).unwrap();
        assert!(g3 > 5.0 * g, "{g3} vs {g}");
        let line: Vec<[f64; 3]> = (0..5).map(|i| [i as f64, 3.0, 0.0]).collect();
        assert_eq!(gradient_sigma_per_height(&moments(&line)), None);
        let m = Margins::from_height_sigma(0.02, 5, 0.125, 0.0, 2.0);
        let fitted = m.with_fitted_slope(0.02, Some(g3), 0.125, 0.0, 2.0);
        assert!(fitted.slope_deg > 5.0 * m.slope_deg && fitted.step_m == m.step_m);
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

    #[test]
    fn a_margin_makes_a_noisy_step_safe_and_a_huge_one_unknown() {
        // undecided at a margin of 0.75 of the critical value (the default is 0.4)
        let p = TerrainParams {
            undecided_fraction: 0.75,
            ..TerrainParams::default()
        };
        let flat = Some(PlaneFit {
            slope_deg: 1.0,
            roughness_m: 0.01,
        });
        // A 0.19 m step is unsafe when certain ...
        assert!(goodness(flat, 0.19, &p) < p.unsafe_below);
        // ... safe-ish when 0.1 m of it is noise (margin below half the critical 0.2 m) ...
        let m = Margins {
            step_m: 0.09,
            ..Margins::default()
        };
        let g = goodness_with_margins(flat, 0.19, &m, &p);
        assert!(g >= p.unsafe_below && g.is_finite(), "{g}");
        // ... unknown when the margin is too large to decide ...
        let m = Margins {
            step_m: 0.15,
            ..Margins::default()
        };
        assert!(goodness_with_margins(flat, 0.19, &m, &p).is_nan());
        // ... and still unsafe when it exceeds the critical value by more than the margin.
        assert!(goodness_with_margins(flat, 0.5, &m, &p) < p.unsafe_below);
        // A clearly flat cell with a large margin is decided: safe.
        assert!(goodness_with_margins(flat, 0.0, &m, &p) >= p.safe_above);
        let z = Margins::from_height_sigma(0.0, 5, 0.125, 0.0, 2.0);
        assert_eq!(z, Margins::default());
        let m = Margins::from_height_sigma(0.02, 5, 0.125, 0.0, 2.0);
        assert!((m.step_m - 0.0566).abs() < 1e-3 && (m.roughness_m - 0.04).abs() < 1e-6);
        assert!((m.slope_deg - 2.0 * (0.02f32 * 12f32.sqrt() / 3.125).to_degrees()).abs() < 1e-4);
    }
}
