//! One pass over the points into per-cell accumulators (flat array, no hashing).
//!
//! Each cell keeps its point count, lowest and highest height, and the raw moments of
//! its points with x, y taken relative to the **cell centre** in cell units
//! (u, v ∈ [−½, ½)) and z in metres: Σu, Σv, Σz, Σu², Σuv, Σv², Σuz, Σvz, Σz², in f64.
//! Keeping u, v small makes the per-point sums exact enough that the plane fit sees the
//! true position of every point, not only its cell.

use crate::{GridGeometry, HeightVariance};

/// The statistics of one cell's points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CellAccum {
    pub n: u32,
    pub z_min: f32,
    pub z_max: f32,
    /// Σu, Σv, Σz, Σu², Σuv, Σv², Σuz, Σvz, Σz².
    pub sums: [f64; 9],
}

impl CellAccum {
    pub const EMPTY: CellAccum = CellAccum {
        n: 0,
        z_min: f32::INFINITY,
        z_max: f32::NEG_INFINITY,
        sums: [0.0; 9],
    };

    /// The mean height of the cell's points and their spread (population variance of
    /// the heights, never negative), m and m²; for a cell holding at least one point.
    #[inline]
    pub fn mean_and_spread(&self) -> (f64, f64) {
        let n = f64::from(self.n);
        let mean = self.sums[2] / n;
        (mean, (self.sums[8] / n - mean * mean).max(0.0))
    }

    /// Adds one point at offset (u, v) from the cell centre (cell units), height `z` (m).
    #[inline(always)]
    pub fn add(&mut self, u: f64, v: f64, z: f32) {
        let zd = f64::from(z);
        self.n += 1;
        self.z_min = self.z_min.min(z);
        self.z_max = self.z_max.max(z);
        let s = &mut self.sums;
        s[0] += u;
        s[1] += v;
        s[2] += zd;
        s[3] += u * u;
        s[4] += u * v;
        s[5] += v * v;
        s[6] += u * zd;
        s[7] += v * zd;
        s[8] += zd * zd;
    }
}

/// Adds every finite point inside the grid to its cell; returns how many were binned.
/// `cells` must hold `geometry.len()` accumulators (reset by the caller).
/// Points with `z > max_height_m` are skipped.
pub(crate) fn bin_points(
    geometry: &GridGeometry,
    points: &[[f32; 3]],
    max_height_m: f32,
    cells: &mut [CellAccum],
) -> usize {
    // Finite z only: z ≥ −f32::MAX rejects −inf and NaN, z ≤ z_cap rejects +inf.
    let z_cap = max_height_m.min(f32::MAX);
    let inv_cell = 1.0 / geometry.cell_m;
    let x_left = geometry.x_min_m;
    let y_far = geometry.y_max_m();
    let cols_f = geometry.cols as f32;
    let rows_f = geometry.rows as f32;
    let cols = geometry.cols;
    let mut binned = 0usize;
    for &[x, y, z] in points {
        let fx = (x - x_left) * inv_cell;
        let fy = (y_far - y) * inv_cell;
        // Also rejects NaN (every comparison with NaN is false).
        if !(fx >= 0.0 && fx < cols_f && fy >= 0.0 && fy < rows_f && z >= -f32::MAX && z <= z_cap) {
            continue;
        }
        let col = fx as usize;
        let row = fy as usize;
        let Some(cell) = cells.get_mut(row * cols + col) else {
            continue;
        };
        let u = f64::from(fx - col as f32 - 0.5);
        let v = f64::from(row as f32 + 0.5 - fy);
        cell.add(u, v, z);
        binned += 1;
    }
    binned
}

/// Σ of the height variances (m²) of the points [`bin_points`] bins, per cell, into
/// `sums` (cleared first). `variance` per point must match `points` (checked by the caller).
pub(crate) fn bin_variance_sums(
    geometry: &GridGeometry,
    points: &[[f32; 3]],
    variance: HeightVariance<'_>,
    max_height_m: f32,
    sums: &mut [f64],
) {
    sums.fill(0.0);
    let z_cap = max_height_m.min(f32::MAX);
    let inv_cell = 1.0 / geometry.cell_m;
    let (x_left, y_far) = (geometry.x_min_m, geometry.y_max_m());
    let (cols_f, rows_f, cols) = (geometry.cols as f32, geometry.rows as f32, geometry.cols);
    for (k, &p) in points.iter().enumerate() {
        let [x, y, z] = p;
        let fx = (x - x_left) * inv_cell;
        let fy = (y_far - y) * inv_cell;
        if !(fx >= 0.0 && fx < cols_f && fy >= 0.0 && fy < rows_f && z >= -f32::MAX && z <= z_cap) {
            continue;
        }
        let var = match variance {
            HeightVariance::Constant(v) => v,
            HeightVariance::PerPoint(v) => v.get(k).copied().unwrap_or(0.0),
            HeightVariance::Stereo(noise) => noise.height_variance_m2(p),
        };
        if let Some(s) = sums.get_mut(fy as usize * cols + fx as usize) {
            if var.is_finite() && var >= 0.0 {
                *s += f64::from(var);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_land_in_their_cells_with_local_offsets() {
        let g = GridGeometry::from_extent(0.5, 2.0, 2.0).unwrap();
        let mut cells = vec![CellAccum::EMPTY; g.len()];
        // Cell centre (-0.75, 1.75) is col 0, row 0 (far-left). Offset +0.125 m in x is
        // u = +0.25 cell; offset -0.125 m in y (towards the robot) is v = -0.25.
        let pts = [
            [-0.625, 1.625, 0.3],
            [-0.75, 1.75, 0.1],
            [f32::NAN, 1.0, 0.0],
            [5.0, 1.0, 0.0],
            [0.0, 1.0, f32::INFINITY],
        ];
        assert_eq!(bin_points(&g, &pts, f32::INFINITY, &mut cells), 2);
        let mut low = vec![CellAccum::EMPTY; g.len()];
        assert_eq!(bin_points(&g, &pts, 0.2, &mut low), 1);
        let c = cells[0];
        assert_eq!(c.n, 2);
        assert_eq!((c.z_min, c.z_max), (0.1, 0.3));
        assert!((c.sums[0] - 0.25).abs() < 1e-6);
        assert!((c.sums[1] + 0.25).abs() < 1e-6);
        assert!((c.sums[2] - 0.4).abs() < 1e-6);
        assert_eq!(cells.iter().map(|c| c.n).sum::<u32>(), 2);
    }
}
