//! The kernel's buffers of one band (one thread) and the rows it is handed.

use crate::geometry::{Geometry, RowCosts, LANE_GROUP, NONE};

/// The kernel's scratch of one band (one thread): column sums and the state of one row.
#[derive(Default)]
pub(crate) struct KernelScratch {
    /// Column SADs, `columns * lanes`, column c at (c + radius) * lanes.
    pub hsad: Vec<u16>,
    /// Running horizontal sums (lanes).
    pub sums: Vec<u16>,
    /// Masked costs of the current pixel (lanes).
    pub costs: Vec<u16>,
    /// Running right-image minima and their indices (lanes + one all-NONE group).
    pub rmin: Vec<u16>,
    pub ridx: Vec<u16>,
    /// Disparity index of each lane (lanes - 1 - k).
    pub tvals: Vec<u16>,
    /// NONE on pad lanes, 0 elsewhere.
    pub padmask: Vec<u16>,
    /// Masked costs of every column of the row (AVX2 kernel): row x + 1 of
    /// `cost_stride()` lanes, the first row and the lanes past `lanes` stay NONE,
    /// so the diagonal right-image search needs no masks.
    pub cmat: Vec<u16>,
    /// The row's results.
    pub row: RowCosts,
}

impl KernelScratch {
    /// Sizes every buffer for `g` (allocates only when `g` grows).
    pub fn prepare(&mut self, g: &Geometry) {
        let lanes = g.lanes;
        resize(&mut self.hsad, g.columns() * lanes, 0);
        resize(&mut self.sums, lanes, 0);
        resize(&mut self.costs, lanes, 0);
        resize(&mut self.rmin, lanes + LANE_GROUP, NONE);
        resize(&mut self.ridx, lanes + LANE_GROUP, NONE);
        self.tvals.clear();
        self.tvals
            .extend((0..lanes).map(|k| (lanes - 1 - k) as u16));
        self.padmask.clear();
        self.padmask
            .extend((0..lanes).map(|k| if k < lanes - g.range { NONE } else { 0 }));
        resize(&mut self.cmat, (g.width + 1) * g.cost_stride(), NONE);
        for v in [
            &mut self.row.best,
            &mut self.row.cost,
            &mut self.row.cost_dm1,
            &mut self.row.cost_dp1,
            &mut self.row.second,
            &mut self.row.right,
        ] {
            resize(v, g.width, NONE);
        }
    }

    pub fn bytes(&self) -> usize {
        let r = &self.row;
        2 * (self.hsad.capacity()
            + self.sums.capacity()
            + self.costs.capacity()
            + self.rmin.capacity()
            + self.ridx.capacity()
            + self.tvals.capacity()
            + self.padmask.capacity()
            + self.cmat.capacity()
            + r.best.capacity()
            + r.cost.capacity()
            + r.cost_dm1.capacity()
            + r.cost_dp1.capacity()
            + r.second.capacity()
            + r.right.capacity())
    }
}

/// Clears `v` and fills it with `len` copies of `value` (keeping its allocation).
pub(crate) fn resize(v: &mut Vec<u16>, len: usize, value: u16) {
    v.clear();
    v.resize(len, value);
}

/// Rows handed to the kernel: padded prefiltered rows entering (`new`) and
/// leaving (`old`) the vertical window.
pub(crate) struct RowPair<'a> {
    pub lnew: &'a [u8],
    pub rnew: &'a [u8],
    pub lold: &'a [u8],
    pub rold: &'a [u8],
}
