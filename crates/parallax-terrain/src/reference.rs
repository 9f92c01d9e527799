//! The ground reference of [`StepFrom::MedianReference`](crate::StepFrom): for each
//! cell, the median of its patch's known cell mean heights and that median's σ.
//!
//! The median of n cell means with σ_j has σ ≈ √(π/2)·√(mean σ_j² / n) (the normal
//! median's efficiency); a rock covering less than half the patch leaves it on the
//! ground. The step is then measured from this reference to the patch's highest and
//! lowest cells, not between two extremes that noise biases apart:
//!
//! ```text
//! step    = max(top − ref, ref − bottom)
//! step_lo = max(max(top − kσ) − (ref + kσ_ref), (ref − kσ_ref) − min(bottom + kσ))
//! step_hi = max(max(top + kσ) − (ref − kσ_ref), (ref + kσ_ref) − min(bottom − kσ))
//! ```
//!
//! The median costs O(patch) per cell (selection over at most (2r+1)² values), unlike the
//! other patch statistics; at the default 5 × 5 patch that is 25 values.

/// √(π/2): σ of the median of n normal values over σ/√n.
const MEDIAN_EFFICIENCY: f32 = 1.253_314_1;

/// Per-cell patch median and its σ, allocated once per grid.
#[derive(Clone, Debug, Default)]
pub(crate) struct PatchReference {
    /// Patch median of the known cell means, m (NaN when the patch has none).
    pub median: Vec<f32>,
    /// σ of that median, m (0 without σ).
    pub sigma: Vec<f32>,
    window: Vec<f32>,
}

impl PatchReference {
    /// Computes the reference of every cell of a `cols × rows` raster of cell means
    /// `means` (non-finite = unknown) over the square patch of radius `r`, with the
    /// cells' σ `sigma` when given (NaN = certain).
    pub fn compute(
        &mut self,
        means: &[f32],
        sigma: Option<&[f32]>,
        (cols, rows, r): (usize, usize, usize),
    ) {
        let n = cols * rows;
        self.median.clear();
        self.median.resize(n, f32::NAN);
        self.sigma.clear();
        self.sigma.resize(n, 0.0);
        for row in 0..rows {
            let (r0, r1) = (row.saturating_sub(r), (row + r).min(rows - 1));
            for col in 0..cols {
                let i = row * cols + col;
                if !means[i].is_finite() {
                    continue;
                }
                let (c0, c1) = (col.saturating_sub(r), (col + r).min(cols - 1));
                self.window.clear();
                let mut var_sum = 0.0f32;
                for rr in r0..=r1 {
                    for cc in c0..=c1 {
                        let j = rr * cols + cc;
                        if means[j].is_finite() {
                            self.window.push(means[j]);
                            if let Some(s) = sigma.map(|s| s[j]).filter(|s| s.is_finite()) {
                                var_sum += s * s;
                            }
                        }
                    }
                }
                let k = self.window.len();
                let mid = k / 2;
                let (_, m, _) = self.window.select_nth_unstable_by(mid, f32::total_cmp);
                self.median[i] = *m;
                let kf = k as f32;
                self.sigma[i] = MEDIAN_EFFICIENCY * (var_sum / kf).sqrt() / kf.sqrt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rock_in_the_patch_leaves_the_median_on_the_ground() {
        let (cols, rows) = (7, 7);
        let mut means = vec![0.05f32; cols * rows];
        // A 3 × 3 rock 0.3 m high at the centre, one unknown cell.
        for row in 2..5 {
            for col in 2..5 {
                means[row * cols + col] = 0.35;
            }
        }
        means[0] = f32::NAN;
        let sigma = vec![0.02f32; cols * rows];
        let mut p = PatchReference::default();
        p.compute(&means, Some(&sigma), (cols, rows, 2));
        let c = 3 * cols + 3;
        assert_eq!(p.median[c], 0.05);
        // σ of the median of 25 values of σ 2 cm.
        assert!(
            (p.sigma[c] - 1.2533 * 0.02 / 5.0).abs() < 1e-5,
            "{}",
            p.sigma[c]
        );
        assert!(p.median[0].is_nan());
        p.compute(&means, None, (cols, rows, 2));
        assert_eq!((p.median[c], p.sigma[c]), (0.05, 0.0));
    }
}
