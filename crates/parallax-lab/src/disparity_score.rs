//! Disparity against ground truth, the way every experiment here counts it: over the
//! pixels the truth has, a missing estimate counts as bad (as
//! `shared/tools/eval_disparity.py`'s "bad-N all").

use parallax_image::Image;

/// The signed errors of the estimates at the pixels the truth has.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthErrors {
    /// Pixels with a finite ground-truth disparity.
    pub truth_pixels: usize,
    /// estimate − truth, px, at those pixels that also have an estimate (f32 difference).
    pub errors_px: Vec<f64>,
}

/// Compares `estimate` with `truth` pixel by pixel (non-finite = none).
pub fn errors_against_truth(estimate: &Image<f32>, truth: &Image<f32>) -> TruthErrors {
    let mut truth_pixels = 0;
    let mut errors_px = Vec::new();
    for (&d, &gt) in estimate.data().iter().zip(truth.data()) {
        if !gt.is_finite() {
            continue;
        }
        truth_pixels += 1;
        if d.is_finite() {
            errors_px.push(f64::from(d - gt));
        }
    }
    TruthErrors {
        truth_pixels,
        errors_px,
    }
}

impl TruthErrors {
    /// Share of truth pixels with an estimate, 0..=1 (`None` without truth pixels).
    pub fn density(&self) -> Option<f64> {
        (self.truth_pixels > 0).then(|| self.errors_px.len() as f64 / self.truth_pixels as f64)
    }

    /// Percentage of truth pixels whose estimate is missing or off by more than
    /// `tolerance_px` ("bad-N all").
    pub fn bad_pct(&self, tolerance_px: f32) -> f64 {
        let tolerance = f64::from(tolerance_px);
        let good = self
            .errors_px
            .iter()
            .filter(|e| e.abs() <= tolerance)
            .count();
        100.0 - 100.0 * good as f64 / self.truth_pixels.max(1) as f64
    }

    /// Percentage of truth pixels with an estimate.
    pub fn density_pct(&self) -> f64 {
        100.0 * self.errors_px.len() as f64 / self.truth_pixels.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_estimates_count_as_bad_and_pixels_without_truth_are_skipped() {
        let mut truth = Image::new(4, 1, 10.0f32);
        truth.set(3, 0, f32::INFINITY);
        let mut estimate = Image::new(4, 1, 10.0f32);
        estimate.set(1, 0, 13.0); // 3 px off
        estimate.set(2, 0, f32::INFINITY); // missing
        estimate.set(3, 0, 99.0); // no truth there
        let e = errors_against_truth(&estimate, &truth);
        assert_eq!(e.truth_pixels, 3);
        assert_eq!(e.errors_px, vec![0.0, 3.0]);
        assert!((e.bad_pct(2.0) - 200.0 / 3.0).abs() < 1e-9);
        assert!((e.bad_pct(3.0) - 100.0 / 3.0).abs() < 1e-9);
        assert!((e.density_pct() - 200.0 / 3.0).abs() < 1e-9);
        assert_eq!(e.density(), Some(2.0 / 3.0));
        let none = errors_against_truth(&estimate, &Image::new(4, 1, f32::NAN));
        assert_eq!(none.density(), None);
    }
}
