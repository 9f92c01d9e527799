//! Acuity: obstacle detection range when the matcher's measured disparity noise and the
//! mapper's minimum points per cell, not only the sub-pixel step, limit what the terrain map
//! can see — the configuration equation the paper asked for (Section 7.2) and left open.
//!
//! The model and its constants come from the terrain-fidelity study (`parallax fidelity`
//! on rendered rock fields with exact ground truth; docs/fidelity-results.md). `parallax
//! design` reports it beside eq. 12 (`y_max_acuity_m` beside `y_max_m`).

use crate::equations;

/// Cell side the design tool assumes for the points-per-cell limit (the Stereo Mapper's
/// default, the finer of the paper's two cells, Section 7.2).
pub const DESIGN_MAP_CELL_M: f64 = 0.125;
/// Points a cell needs to be known (the Stereo Mapper's default `min_points`).
pub const DESIGN_MIN_POINTS: f64 = 3.0;

/// Δ_eff = sqrt(Δdisp² + (k σ)²) (px): the sub-pixel step combined in quadrature with k
/// times the matcher's disparity noise σ.
pub fn effective_disparity_step_px(
    disparity_step_px: f64,
    disparity_noise_px: f64,
    sigma_multiplier: f64,
) -> f64 {
    disparity_step_px.hypot(sigma_multiplier * disparity_noise_px)
}

// ---------------------------------------------------------------------------------------------
// The fitted acuity model (terrain-fidelity study, `parallax fidelity`; see
// docs/fidelity-results.md). Two limits, the nearer wins:
//
// 1. Points per cell (the limit the paper hit at 160x120 and 80x60). A ground cell of side c at
//    slant range d, seen from height H, covers about (f c / d)·(f c H / d²) pixels of a camera
//    with focal length f = N_col / (2 tan(Γ/2)) px; with a fraction ρ of pixels carrying a valid
//    disparity it receives ρ f² c² H / d³ points. It is known while that is ≥ n_min:
//
//      d_known = (ρ f² c² H / n_min)^(1/3),   y_known = sqrt(d_known² − H²).
//
// 2. Acuity under disparity noise (the paper's "signal-to-noise"). A disparity error δ moves a
//    point along its viewing ray by ΔZ = Z² δ / (b f); a ray that meets the ground at slant range
//    d descends at sin φ = H / d, so the point's *height* moves by only H Z δ / (b f) ≈ H d δ / (b f)
//    (eq. 11 takes the whole depth error as height error, which is d/H times too pessimistic for
//    a camera looking along the ground). With the sub-pixel step and k times the matcher's noise σ
//    combined, Δ_eff = sqrt(Δdisp² + (k σ)²):
//
//      h_min(d) ≈ H d Δ_eff / (b f),   d_noise = h b f / (H Δ_eff)   (h = h_obs / 2, as eq. 12).
//
// Detection range: y_detect = sqrt(min(d_known, d_noise)² − H²). ρ, k and σ are fitted to the
// rendered rock fields (FITTED_* below).
// ---------------------------------------------------------------------------------------------

/// ρ: effective fraction of pixels that yield a point in a cell (fitted: density × the loss at
/// occlusions, borders and the matcher's filters).
pub const FITTED_POINT_DENSITY: f64 = 1.03;
/// The block matcher's mean density (valid fraction) on the 84 rendered maps ρ was fitted to
/// (docs/fidelity-results.md, first run: 0.92 / 0.89 / 0.84 at σ 1.5, 0.86 / 0.88 / 0.84 at
/// σ 6 and 0.55 / 0.86 / 0.83 at σ 12 for 320 / 160 / 80 columns, weighted by scenes: 0.846).
/// ρ carries that density, so a matcher measured at density p has ρ = FITTED_POINT_DENSITY ·
/// p / FITTED_MATCHER_DENSITY ([`point_density_from_valid_fraction`]).
pub const FITTED_MATCHER_DENSITY: f64 = 0.846;
/// k fitted to the measured detection ranges (replaces the assumed 3 of the first version).
pub const FITTED_SIGMA_MULTIPLIER: f64 = 0.2;
/// σ: the block matcher's disparity noise on the rendered scenes (robust σ, px).
pub const FITTED_DISPARITY_NOISE_PX: f64 = 0.15;

/// Slant range (m) out to which cells of side `cell_m` get at least `min_points` points:
/// d_known = (ρ f² c² H / n_min)^(1/3) with ρ = `point_density`.
pub fn known_slant_range_with_density_m(
    columns: u32,
    fov_deg: f64,
    cell_m: f64,
    camera_height_m: f64,
    min_points: f64,
    point_density: f64,
) -> f64 {
    let f = equations::focal_length_px(columns, fov_deg);
    (point_density * f * f * cell_m * cell_m * camera_height_m / min_points.max(1e-9)).cbrt()
}

/// ρ for a matcher whose measured density (valid pixels / all pixels) is `valid_fraction`:
/// the fitted ρ scaled by that density over the density it was fitted at,
/// ρ = FITTED_POINT_DENSITY · p / FITTED_MATCHER_DENSITY. The rest of ρ (it exceeds 1) is the
/// geometry the footprint formula leaves out, which does not depend on the matcher.
pub fn point_density_from_valid_fraction(valid_fraction: f64) -> f64 {
    FITTED_POINT_DENSITY * valid_fraction / FITTED_MATCHER_DENSITY
}

/// ρ for a design: from the measured density when there is one (`camera.disparity_density`),
/// else the fitted [`FITTED_POINT_DENSITY`].
pub fn point_density(valid_fraction: Option<f64>) -> f64 {
    valid_fraction.map_or(FITTED_POINT_DENSITY, point_density_from_valid_fraction)
}

/// Ground range (m) to which a terrain map with cells of `cell_m` is known, with ρ =
/// `point_density`.
pub fn known_range_with_density_m(
    columns: u32,
    fov_deg: f64,
    cell_m: f64,
    camera_height_m: f64,
    min_points: f64,
    point_density: f64,
) -> f64 {
    let d = known_slant_range_with_density_m(
        columns,
        fov_deg,
        cell_m,
        camera_height_m,
        min_points,
        point_density,
    );
    equations::ground_range_m(d, camera_height_m)
}

/// Ground range (m) to which a terrain map with cells of `cell_m` is known, with the fitted ρ.
pub fn known_range_m(
    columns: u32,
    fov_deg: f64,
    cell_m: f64,
    camera_height_m: f64,
    min_points: f64,
) -> f64 {
    known_range_with_density_m(
        columns,
        fov_deg,
        cell_m,
        camera_height_m,
        min_points,
        FITTED_POINT_DENSITY,
    )
}

/// Slant range (m) at which a height step `height_m` stays resolvable for a camera at
/// `camera_height_m` looking along the ground: d = h b f / (H Δ_eff), Δ_eff = sqrt(Δdisp² + (k σ)²).
#[allow(clippy::too_many_arguments)]
pub fn grazing_slant_range_m(
    height_m: f64,
    baseline_m: f64,
    columns: u32,
    fov_deg: f64,
    disparity_step_px: f64,
    disparity_noise_px: f64,
    sigma_multiplier: f64,
    camera_height_m: f64,
) -> f64 {
    let step = effective_disparity_step_px(disparity_step_px, disparity_noise_px, sigma_multiplier);
    height_m * baseline_m * equations::focal_length_px(columns, fov_deg) / (camera_height_m * step)
}

/// Eq. 12 with Δdisp replaced by Δ_eff = sqrt(Δdisp² + (k σ)²) (the depth-error form, kept for
/// comparison): d = sqrt(h b f / Δ_eff).
pub fn noise_slant_range_m(
    height_m: f64,
    baseline_m: f64,
    columns: u32,
    fov_deg: f64,
    disparity_step_px: f64,
    disparity_noise_px: f64,
    sigma_multiplier: f64,
) -> f64 {
    let step = effective_disparity_step_px(disparity_step_px, disparity_noise_px, sigma_multiplier);
    equations::detection_range_m(height_m, baseline_m, columns, fov_deg, step)
}

/// The acuity model's obstacle detection range on the ground (m): the nearer of the
/// points-per-cell limit and the noise limit, with the fitted ρ and k.
#[allow(clippy::too_many_arguments)]
pub fn acuity_detection_range_m(
    height_m: f64,
    baseline_m: f64,
    columns: u32,
    fov_deg: f64,
    disparity_step_px: f64,
    disparity_noise_px: f64,
    cell_m: f64,
    camera_height_m: f64,
    min_points: f64,
) -> f64 {
    acuity_detection_range_with_density_m(
        height_m,
        baseline_m,
        columns,
        fov_deg,
        disparity_step_px,
        disparity_noise_px,
        cell_m,
        camera_height_m,
        min_points,
        FITTED_POINT_DENSITY,
    )
}

/// [`acuity_detection_range_m`] with ρ = `point_density` (e.g. from a measured density,
/// [`point_density_from_valid_fraction`]).
#[allow(clippy::too_many_arguments)]
pub fn acuity_detection_range_with_density_m(
    height_m: f64,
    baseline_m: f64,
    columns: u32,
    fov_deg: f64,
    disparity_step_px: f64,
    disparity_noise_px: f64,
    cell_m: f64,
    camera_height_m: f64,
    min_points: f64,
    point_density: f64,
) -> f64 {
    let known = known_slant_range_with_density_m(
        columns,
        fov_deg,
        cell_m,
        camera_height_m,
        min_points,
        point_density,
    );
    let noise = grazing_slant_range_m(
        height_m,
        baseline_m,
        columns,
        fov_deg,
        disparity_step_px,
        disparity_noise_px,
        FITTED_SIGMA_MULTIPLIER,
        camera_height_m,
    );
    equations::ground_range_m(known.min(noise), camera_height_m)
}

#[cfg(test)]
mod fitted_model_tests {
    use super::*;

    #[test]
    fn known_range_grows_as_cell_to_the_two_thirds_and_halving_columns_equals_doubling_cells() {
        // d³ ∝ f² c²: 160 columns with 25 cm cells = 320 columns with 12.5 cm cells (paper Fig. 10).
        let a = known_slant_range_with_density_m(320, 62.6, 0.125, 1.44, 3.0, 0.5);
        let b = known_slant_range_with_density_m(160, 62.6, 0.25, 1.44, 3.0, 0.5);
        assert!((a - b).abs() < 1e-9, "{a} {b}");
        let c = known_slant_range_with_density_m(320, 62.6, 0.25, 1.44, 3.0, 0.5);
        assert!((c / a - 2f64.powf(2.0 / 3.0)).abs() < 1e-9);
    }

    #[test]
    fn without_noise_and_with_dense_points_the_model_is_eq_12() {
        let eq12 = equations::detection_range_m(0.1, 0.2, 80, 62.6, 0.125);
        let noise = noise_slant_range_m(0.1, 0.2, 80, 62.6, 0.125, 0.0, 3.0);
        assert!((eq12 - noise).abs() < 1e-12);
        // Noise shortens the range.
        assert!(noise_slant_range_m(0.1, 0.2, 80, 62.6, 0.125, 0.3, 3.0) < eq12);
    }
}

#[cfg(test)]
mod density_tests {
    use super::*;

    #[test]
    fn rho_follows_the_measured_density_and_is_the_fitted_one_at_the_fitted_density() {
        assert_eq!(point_density(None), FITTED_POINT_DENSITY);
        let at_fit = point_density(Some(FITTED_MATCHER_DENSITY));
        assert!((at_fit - FITTED_POINT_DENSITY).abs() < 1e-12);
        let half = point_density(Some(FITTED_MATCHER_DENSITY / 2.0));
        assert!((half - FITTED_POINT_DENSITY / 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_denser_matcher_knows_farther_as_the_cube_root_of_the_density() {
        let range = |p: f64| {
            known_slant_range_with_density_m(320, 62.6, 0.125, 1.44, 3.0, point_density(Some(p)))
        };
        let (sparse, dense) = (range(0.48), range(0.96));
        assert!(dense > sparse, "{dense} <= {sparse}");
        assert!((dense / sparse - 2f64.cbrt()).abs() < 1e-9);
        // the ground range grows too, and so does the detection range while points per cell bind
        let ground = |p: f64| known_range_with_density_m(320, 62.6, 0.125, 1.44, 3.0, p);
        assert!(ground(0.9) > ground(0.4));
        let detect = |p: f64| {
            acuity_detection_range_with_density_m(
                0.1, 0.2, 320, 62.6, 0.125, 0.15, 0.125, 1.44, 3.0, p,
            )
        };
        assert!(detect(0.9) > detect(0.4));
        assert_eq!(
            detect(FITTED_POINT_DENSITY),
            acuity_detection_range_m(0.1, 0.2, 320, 62.6, 0.125, 0.15, 0.125, 1.44, 3.0)
        );
    }
}

#[cfg(test)]
mod grazing_tests {
    use super::*;

    #[test]
    fn grazing_range_is_h_b_f_over_h_delta_and_beats_eq_12_for_a_low_camera() {
        let f = equations::focal_length_px(80, 62.6);
        let d = grazing_slant_range_m(0.1, 0.2, 80, 62.6, 0.125, 0.0, 0.2, 1.44);
        assert!((d - 0.1 * 0.2 * f / (1.44 * 0.125)).abs() < 1e-12);
        let eq12 = equations::detection_range_m(0.1, 0.2, 80, 62.6, 0.125);
        assert!(d > eq12, "{d} vs {eq12}");
        // Noise shortens it; the fitted model never exceeds the points-per-cell limit.
        assert!(grazing_slant_range_m(0.1, 0.2, 80, 62.6, 0.125, 1.0, 1.0, 1.44) < d);
        let y = acuity_detection_range_m(
            0.1,
            0.2,
            80,
            62.6,
            0.125,
            FITTED_DISPARITY_NOISE_PX,
            0.125,
            1.44,
            3.0,
        );
        assert!(y <= known_range_m(80, 62.6, 0.125, 1.44, 3.0) + 1e-9);
    }
}
