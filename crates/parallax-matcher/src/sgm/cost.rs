//! The matching cost of one row: census Hamming distance plus the weighted x-Sobel
//! difference, the right pixel clamped to the image.

use super::params::COST_INVALID;

/// One row's inputs of the matching cost: census codes and (with a gradient weight)
/// x-Sobel responses of both images.
#[derive(Clone, Copy)]
pub(crate) struct CostInputs<'a> {
    pub census_l: &'a [u64],
    pub census_r: &'a [u64],
    pub grad_l: &'a [u8],
    pub grad_r: &'a [u8],
    /// Weight of |Δ gradient| in sixteenths (0 = census only).
    pub grad_weight: u8,
}

/// Per-row scratch of the vector cost kernels (the right row rearranged so that every
/// pixel's disparities are plain loads).
#[derive(Default)]
pub(crate) struct CostScratch {
    pub(crate) census: Vec<u64>,
    pub(crate) grad: Vec<u8>,
}

impl CostScratch {
    pub(crate) fn bytes(&self) -> usize {
        8 * self.census.capacity() + self.grad.capacity()
    }
}

impl CostInputs<'_> {
    /// The cost of left pixel x against right pixel xr.
    #[inline(always)]
    pub(crate) fn at(&self, x: usize, xr: usize) -> u8 {
        let census = (self.census_l[x] ^ self.census_r[xr]).count_ones();
        let grad = if self.grad_weight == 0 {
            0
        } else {
            u32::from(self.grad_l[x].abs_diff(self.grad_r[xr])) * u32::from(self.grad_weight) / 16
        };
        (census + grad) as u8
    }
}

/// Matching costs of one row: `cost[x * dp + j]` = Hamming distance of the census codes
/// of left pixel x and right pixel `x − (min_d + j)` (plus the weighted gradient
/// difference), that pixel clamped to the image (so a flat border has flat costs, and
/// the paths see no false edge there), and [`COST_INVALID`] for the padding lanes
/// beyond the range.
#[inline(always)]
pub(crate) fn cost_row(
    inputs: &CostInputs<'_>,
    min_d: i32,
    range: usize,
    dp: usize,
    cost: &mut [u8],
) {
    let w = inputs.census_l.len();
    for (x, out) in cost.chunks_exact_mut(dp).take(w).enumerate() {
        pixel_cost(inputs, x, min_d, range, out);
    }
}

/// [`cost_row`] of pixel x.
#[inline(always)]
pub(crate) fn pixel_cost(
    inputs: &CostInputs<'_>,
    x: usize,
    min_d: i32,
    range: usize,
    out: &mut [u8],
) {
    let w = inputs.census_l.len() as i64;
    out.fill(COST_INVALID);
    let top = x as i64 - i64::from(min_d);
    for (j, o) in out[..range].iter_mut().enumerate() {
        let xr = (top - j as i64).clamp(0, w - 1) as usize;
        *o = inputs.at(x, xr);
    }
}

/// Lanes `lo..hi` of pixel x whose right pixel `x − (min_d + j)` lies in `0..width`.
#[inline(always)]
pub(crate) fn valid_lanes(x: i64, width: i64, min_d: i32, range: usize) -> (usize, usize) {
    // x - min_d - j in [0, width)  <=>  j in (x - min_d - width, x - min_d]
    let top = x - i64::from(min_d);
    let lo = (top - width + 1).clamp(0, range as i64) as usize;
    let hi = (top + 1).clamp(0, range as i64) as usize;
    (lo, hi.max(lo))
}
