//! Fitting the acuity model (`parallax_design::acuity`) to measured fidelity results:
//! ρ from the known ranges (points-per-cell limit), σ per size from the matcher's
//! disparity error, and k from the measured detection ranges.

use std::collections::BTreeMap;

use parallax_bench::stats::{mean, rms};
use parallax_design::{acuity, equations};
use serde::{Deserialize, Serialize};

use super::{FidelityResult, DISPARITY_STEP_PX, OBSTACLE_HEIGHT_M};

/// Grid of k values searched (0 to 20 in steps of 0.05).
const K_STEPS: usize = 400;
const K_STEP: f64 = 0.05;

/// The fitted constants and how well each model predicts the measurements.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AcuityFit {
    /// ρ in d_known = (ρ f² c² H / n_min)^(1/3).
    pub point_density: f64,
    /// Results used for ρ (known range > 0 and short of the map's far edge).
    pub known_range_samples: usize,
    /// RMS error (m) of the known-range model on those results.
    pub known_range_rms_m: f64,
    /// k in Δ_eff = sqrt(Δdisp² + (k σ)²): the largest k that misclassifies the fewest
    /// known rocks (rock detected iff (h/2)·b·f/(H·d) ≥ Δ_eff), and the smallest such k.
    pub sigma_multiplier: f64,
    pub sigma_multiplier_min: f64,
    /// Known rocks used for k, and how many the fitted k misclassifies.
    pub rock_samples: usize,
    pub rock_misclassified: usize,
    /// The same rocks classified by eq. 11-12's depth-error form, (h/2)·b·f/d² ≥ Δdisp.
    pub eq12_rock_misclassified: usize,
    /// Mean matcher σ (px) per image width.
    pub disparity_noise_px_by_columns: BTreeMap<usize, f64>,
    /// σ pooled over all sizes (px).
    pub disparity_noise_px: f64,
    /// Results with a measured detection range (not a lower bound).
    pub detection_samples: usize,
    /// RMS error (m) of eq. 12 and of the acuity model on the detection ranges.
    pub eq12_detection_rms_m: f64,
    pub acuity_detection_rms_m: f64,
}

/// Fits ρ, σ and k. `map_depth_m` censors known ranges that reached the map's far edge;
/// `min_points` is the mapper's n_min.
pub fn fit_acuity(results: &[FidelityResult], map_depth_m: f64, min_points: f64) -> AcuityFit {
    let slant = |y: f64, h: f64| (y * y + h * h).sqrt();
    // ρ: geometric mean of n_min d³ / (f² c² H).
    let known: Vec<&FidelityResult> = results
        .iter()
        .filter(|r| r.score.known_range_m > 0.0 && r.score.known_range_m < map_depth_m - 0.75)
        .collect();
    let logs: Vec<f64> = known
        .iter()
        .map(|r| {
            let d = slant(r.score.known_range_m, r.camera_height_m);
            (min_points * d.powi(3)
                / (r.focal_px * r.focal_px * r.cell_m * r.cell_m * r.camera_height_m))
                .ln()
        })
        .collect();
    let rho = if logs.is_empty() {
        acuity::FITTED_POINT_DENSITY
    } else {
        mean(&logs).exp()
    };
    let known_err: Vec<f64> = known
        .iter()
        .map(|r| {
            let d = acuity::known_slant_range_with_density_m(
                r.width as u32,
                r.fov_deg,
                r.cell_m,
                r.camera_height_m,
                min_points,
                rho,
            );
            equations::ground_range_m(d, r.camera_height_m) - r.score.known_range_m
        })
        .collect();
    // σ per width.
    let mut by_cols: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for r in results {
        if let Some(s) = r.disparity_noise_px {
            let e = by_cols.entry(r.width).or_insert((0.0, 0));
            e.0 += s;
            e.1 += 1;
        }
    }
    let sigma_by: BTreeMap<usize, f64> = by_cols
        .iter()
        .map(|(&w, &(s, n))| (w, s / n as f64))
        .collect();
    let pooled = if sigma_by.is_empty() {
        0.0
    } else {
        mean(&sigma_by.values().copied().collect::<Vec<f64>>())
    };
    let half_h = OBSTACLE_HEIGHT_M * equations::NYQUIST_RESOLVE_FRACTION;
    let det: Vec<&FidelityResult> = results
        .iter()
        .filter(|r| {
            r.score.measured_detection_range_m.is_some() && !r.score.detection_range_is_lower_bound
        })
        .collect();
    let predict = |r: &FidelityResult, k: f64| {
        let sigma = sigma_by.get(&r.width).copied().unwrap_or(pooled);
        let cols = r.width as u32;
        let dk = acuity::known_slant_range_with_density_m(
            cols,
            r.fov_deg,
            r.cell_m,
            r.camera_height_m,
            min_points,
            rho,
        );
        let dn = acuity::grazing_slant_range_m(
            half_h,
            r.baseline_m,
            cols,
            r.fov_deg,
            DISPARITY_STEP_PX,
            sigma,
            k,
            r.camera_height_m,
        );
        equations::ground_range_m(dk.min(dn), r.camera_height_m)
    };
    let errors = |k: f64| -> Vec<f64> {
        det.iter()
            .map(|r| predict(r, k) - r.score.measured_detection_range_m.unwrap_or(0.0))
            .collect()
    };
    // k from the per-rock observations (rocks on known cells only: unknown cells are the
    // points-per-cell limit, not acuity).
    let mut rocks: Vec<(f64, bool)> = Vec::new(); // ((h/2) b f / (H d) in px, detected)
    let mut rock_sigma: Vec<f64> = Vec::new();
    let mut eq12_wrong = 0usize;
    for r in results {
        let sigma = sigma_by.get(&r.width).copied().unwrap_or(pooled);
        for o in r.score.rocks_seen.iter().filter(|o| o.known) {
            // Grazing-view acuity: (h/2) b f / (H d) against Δ_eff.
            let d = (o.y_m * o.y_m + r.camera_height_m * r.camera_height_m).sqrt();
            rocks.push((
                0.5 * o.height_m * r.baseline_m * r.focal_px / (r.camera_height_m * d),
                o.detected,
            ));
            rock_sigma.push(sigma);
            let eq12_signal = 0.5 * o.height_m * r.baseline_m * r.focal_px / (d * d);
            eq12_wrong += usize::from((eq12_signal >= DISPARITY_STEP_PX) != o.detected);
        }
    }
    let misclassified = |k: f64| {
        rocks
            .iter()
            .zip(&rock_sigma)
            .filter(|((signal, detected), sigma)| {
                let step = DISPARITY_STEP_PX.hypot(k * **sigma);
                (*signal >= step) != *detected
            })
            .count()
    };
    let mut best_count = usize::MAX;
    let (mut k_lo, mut k_hi) = (0.0, 0.0);
    for i in 0..=K_STEPS {
        let k = i as f64 * K_STEP;
        let c = misclassified(k);
        if c < best_count {
            best_count = c;
            k_lo = k;
            k_hi = k;
        } else if c == best_count {
            k_hi = k;
        }
    }
    let best = (rms(&errors(k_hi)), k_hi);
    let eq12: Vec<f64> = det
        .iter()
        .map(|r| r.predicted_detection_range_m - r.score.measured_detection_range_m.unwrap_or(0.0))
        .collect();
    AcuityFit {
        point_density: rho,
        known_range_samples: known.len(),
        known_range_rms_m: rms(&known_err),
        sigma_multiplier: best.1,
        sigma_multiplier_min: k_lo,
        rock_samples: rocks.len(),
        rock_misclassified: if rocks.is_empty() { 0 } else { best_count },
        eq12_rock_misclassified: eq12_wrong,
        disparity_noise_px_by_columns: sigma_by,
        disparity_noise_px: pooled,
        detection_samples: det.len(),
        eq12_detection_rms_m: rms(&eq12),
        acuity_detection_rms_m: if det.is_empty() { f64::NAN } else { best.0 },
    }
}
