//! The per-patch uncertainty of the evaluation: from each known cell's height σ, the
//! patch's largest σ (for the slope and roughness margins) and the step's confident
//! bounds, each extreme taken with **its own** σ:
//!
//! ```text
//! step_lo = max_patch(top − k·σ) − min_patch(bottom + k·σ)   (the step surely there)
//! step_hi = max_patch(top + k·σ) − min_patch(bottom − k·σ)   (the step possibly there)
//! ```
//!
//! (top, bottom = the cell's mean, or its highest / lowest point, per `StepFrom`). A
//! noisy cell that makes the step is discounted by its own σ; a rock's smooth top over
//! quiet ground is not discounted by the scatter at its edge.

use crate::sliding::{sliding_2d, SlidingBuffers};

/// Buffers of the margin passes, allocated once per grid.
#[derive(Clone, Debug, Default)]
pub(crate) struct PatchMargins {
    /// Per cell: σ (−∞ unknown); top − kσ; bottom + kσ; top + kσ; bottom − kσ.
    pub inputs: [Vec<f32>; 5],
    /// Patch max of σ; max(top − kσ); min(bottom + kσ); max(top + kσ); min(bottom − kσ).
    pub out: [Vec<f32>; 5],
}

impl PatchMargins {
    /// Computes the patch bounds of `n` cells (`cols × rows`, radius `r`): `top`/`bottom`
    /// are the per-cell step inputs (±∞ for unknown cells), `sigma` the cells' σ (NaN
    /// = unknown or certain) and `k` the number of sigmas.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        &mut self,
        top: &[f32],
        bottom: &[f32],
        sigma: &[f32],
        k: f32,
        (cols, rows, r): (usize, usize, usize),
        sliding: &mut SlidingBuffers,
    ) {
        let n = top.len();
        for v in self.inputs.iter_mut().chain(self.out.iter_mut()) {
            v.resize(n, 0.0);
        }
        for i in 0..n {
            let known = top[i].is_finite();
            let s = if known && sigma[i].is_finite() {
                sigma[i].max(0.0)
            } else {
                0.0
            };
            let m = k * s;
            self.inputs[0][i] = if known { s } else { f32::NEG_INFINITY };
            self.inputs[1][i] = top[i] - m;
            self.inputs[2][i] = bottom[i] + m;
            self.inputs[3][i] = top[i] + m;
            self.inputs[4][i] = bottom[i] - m;
        }
        for (j, is_max) in [true, true, false, true, false].into_iter().enumerate() {
            sliding_2d(
                &self.inputs[j],
                cols,
                rows,
                r,
                is_max,
                sliding,
                &mut self.out[j],
            );
        }
    }

    /// (max(top − kσ), min(bottom + kσ), max(top + kσ), min(bottom − kσ)) of cell `i`.
    pub fn extremes(&self, i: usize) -> [f32; 4] {
        let o = &self.out;
        [o[1][i], o[2][i], o[3][i], o[4][i]]
    }

    /// (patch max σ, step_lo, step_hi) of cell `i` after [`compute`](Self::compute).
    pub fn at(&self, i: usize) -> (f32, f32, f32) {
        let o = &self.out;
        let sigma = if o[0][i].is_finite() { o[0][i] } else { 0.0 };
        ((sigma), (o[1][i] - o[2][i]).max(0.0), o[3][i] - o[4][i])
    }
}
