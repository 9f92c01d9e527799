//! Summed-area tables (integral images) of the point moments, so that the moments of
//! any rectangular patch cost four look-ups whatever its size.
//!
//! Channels, in f64: n, ΣX, ΣY, Σz, ΣX², ΣXY, ΣY², ΣXz, ΣYz, Σz², with X, Y the point's
//! position in **cell units** (X = col + u, Y = (rows − 1 − row) + v, so Y grows forward)
//! and z in metres. Cell units keep |X|, |Y| ≤ the grid size (≤ a few hundred), and the
//! patch's central moments are formed from these sums in f64; the relative rounding
//! error of a patch variance is then ~1e-16 × (grid size)² / (patch size)², far below
//! anything the fit can resolve.

use crate::binning::CellAccum;

/// Number of moment channels.
pub(crate) const CHANNELS: usize = 10;
/// One set of moments: n, ΣX, ΣY, Σz, ΣX², ΣXY, ΣY², ΣXz, ΣYz, Σz².
pub(crate) type Moments = [f64; CHANNELS];

/// The moments of one cell's points in grid coordinates (cell units for X, Y).
pub(crate) fn cell_moments(cell: &CellAccum, col: usize, row_from_near: usize) -> Moments {
    let n = f64::from(cell.n);
    let xc = col as f64;
    let yc = row_from_near as f64;
    let [su, sv, sz, suu, suv, svv, suz, svz, szz] = cell.sums;
    [
        n,
        n * xc + su,
        n * yc + sv,
        sz,
        n * xc * xc + 2.0 * xc * su + suu,
        n * xc * yc + xc * sv + yc * su + suv,
        n * yc * yc + 2.0 * yc * sv + svv,
        xc * sz + suz,
        yc * sz + svz,
        szz,
    ]
}

/// The moments of one cell as a single sample of its mean height `z` at its centre
/// (`PlaneFrom::CellMeans`: the plane is fitted to the cell means, equally weighted).
pub(crate) fn mean_moments(z: f64, col: usize, row_from_near: usize) -> Moments {
    let (xc, yc) = (col as f64, row_from_near as f64);
    [
        1.0,
        xc,
        yc,
        z,
        xc * xc,
        xc * yc,
        yc * yc,
        xc * z,
        yc * z,
        z * z,
    ]
}

/// A summed-area table over a `cols × rows` grid: `(rows + 1) × (cols + 1)` entries,
/// entry (r, c) the sum of all cells above-left of it.
#[derive(Clone, Debug, Default)]
pub(crate) struct SummedAreaTable {
    cols: usize,
    rows: usize,
    table: Vec<Moments>,
}

impl SummedAreaTable {
    /// Builds the table from per-cell moments (raster order) in one pass.
    pub fn build(&mut self, cells: &[Moments], cols: usize, rows: usize) {
        self.cols = cols;
        self.rows = rows;
        let stride = cols + 1;
        self.table.clear();
        self.table.resize(stride * (rows + 1), [0.0; CHANNELS]);
        for r in 0..rows {
            let mut running = [0.0f64; CHANNELS];
            for c in 0..cols {
                let cell = &cells[r * cols + c];
                let above = self.table[r * stride + c + 1];
                let out = &mut self.table[(r + 1) * stride + c + 1];
                for k in 0..CHANNELS {
                    running[k] += cell[k];
                    out[k] = above[k] + running[k];
                }
            }
        }
    }

    /// Sum over rows `r0..=r1`, columns `c0..=c1` (inclusive, inside the grid).
    pub fn rect(&self, c0: usize, r0: usize, c1: usize, r1: usize) -> Moments {
        let stride = self.cols + 1;
        let a = &self.table[r0 * stride + c0];
        let b = &self.table[r0 * stride + c1 + 1];
        let c = &self.table[(r1 + 1) * stride + c0];
        let d = &self.table[(r1 + 1) * stride + c1 + 1];
        let mut out = [0.0; CHANNELS];
        for k in 0..CHANNELS {
            out[k] = d[k] - b[k] - c[k] + a[k];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_sums_match_direct_sums() {
        let (cols, rows) = (6, 5);
        let cells: Vec<Moments> = (0..cols * rows)
            .map(|i| {
                let mut m = [0.0; CHANNELS];
                for (k, v) in m.iter_mut().enumerate() {
                    *v = (i * 7 + k * 3) as f64 % 11.0;
                }
                m
            })
            .collect();
        let mut sat = SummedAreaTable::default();
        sat.build(&cells, cols, rows);
        for (c0, r0, c1, r1) in [(0, 0, 5, 4), (1, 2, 3, 3), (4, 0, 4, 0), (2, 1, 5, 4)] {
            let got = sat.rect(c0, r0, c1, r1);
            let mut want = [0.0; CHANNELS];
            for r in r0..=r1 {
                for c in c0..=c1 {
                    for k in 0..CHANNELS {
                        want[k] += cells[r * cols + c][k];
                    }
                }
            }
            assert_eq!(got, want);
        }
    }
}
