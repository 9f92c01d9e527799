//! The cells of a [`FusedTerrainMap`](crate::FusedTerrainMap): one frame's points binned
//! through its pose ([`FrameBins`]), each cell's measurement ([`Measurement`]) and the
//! Kalman update with its outlier gate ([`FusedCell::update`]).

use parallax_geometry::RigidTransform;

use crate::binning::CellAccum;
use crate::GridGeometry;

/// One cell of one frame: its points' accumulator and the sum of their height variances
/// (side by side, so a point touches one place).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FrameCell {
    pub acc: CellAccum,
    pub variance_sum_m2: f64,
}

impl FrameCell {
    pub const EMPTY: FrameCell = FrameCell {
        acc: CellAccum::EMPTY,
        variance_sum_m2: 0.0,
    };
}

/// One frame's points binned into the map's cells; only the cells it touched are listed
/// (and reset after the update).
#[derive(Clone, Debug)]
pub(crate) struct FrameBins {
    pub cells: Vec<FrameCell>,
    pub touched: Vec<usize>,
}

impl FrameBins {
    pub fn new(len: usize) -> Self {
        Self {
            cells: vec![FrameCell::EMPTY; len],
            touched: Vec::new(),
        }
    }

    /// Bins each (point in the frame's ground frame, its height variance) through
    /// `map_from_frame`; skips non-finite points, invalid variances, points whose frame
    /// height is above `max_height_m` and points outside the grid. Returns the count binned.
    pub fn bin(
        &mut self,
        geometry: &GridGeometry,
        points: impl Iterator<Item = ([f32; 3], f32)>,
        map_from_frame: &RigidTransform,
        max_height_m: f32,
    ) -> usize {
        let z_cap = max_height_m.min(f32::MAX);
        let ([r0, r1, r2], t) = map_from_frame.parts_f32();
        let inv_cell = 1.0 / geometry.cell_m;
        // Map-frame cell coordinates as in `bin_points`: fx = (x_map − x_left)/cell.
        let (x_left, y_far) = (geometry.x_min_m, geometry.y_max_m());
        let (cols_f, rows_f, cols) = (geometry.cols as f32, geometry.rows as f32, geometry.cols);
        let mut binned = 0usize;
        for ([x, y, z], var) in points {
            // NaN fails every comparison; this also rejects ±inf heights and variances.
            if !(z >= -f32::MAX && z <= z_cap && (0.0..=f32::MAX).contains(&var)) {
                continue;
            }
            let mx = r0[0] * x + r0[1] * y + r0[2] * z + t[0];
            let my = r1[0] * x + r1[1] * y + r1[2] * z + t[1];
            let mz = r2[0] * x + r2[1] * y + r2[2] * z + t[2];
            let fx = (mx - x_left) * inv_cell;
            let fy = (y_far - my) * inv_cell;
            if !(fx >= 0.0 && fx < cols_f && fy >= 0.0 && fy < rows_f) {
                continue;
            }
            let (col, row) = (fx as usize, fy as usize);
            let i = row * cols + col;
            let Some(cell) = self.cells.get_mut(i) else {
                continue;
            };
            if cell.acc.n == 0 {
                self.touched.push(i);
            }
            let (u, v) = (fx - col as f32 - 0.5, row as f32 + 0.5 - fy);
            cell.acc.add(f64::from(u), f64::from(v), mz);
            cell.variance_sum_m2 += f64::from(var);
            binned += 1;
        }
        binned
    }
}

impl FrameBins {
    /// The frame's noise scale s² = max(1, median over its cells with ≥ `min_points`
    /// points of (height spread) / (mean model point variance)), as
    /// `TerrainMapper::map_with_variance` takes it: a sensor noisier than its model.
    pub fn noise_scale_squared(&self, min_points: u32, ratios: &mut Vec<f64>) -> f64 {
        ratios.clear();
        for &i in &self.touched {
            let Some(c) = self.cells.get(i) else { continue };
            if c.acc.n >= min_points && c.variance_sum_m2 > 0.0 {
                let (_, spread) = c.acc.mean_and_spread();
                ratios.push(spread / (c.variance_sum_m2 / f64::from(c.acc.n)));
            }
        }
        if ratios.is_empty() {
            return 1.0;
        }
        let mid = ratios.len() / 2;
        let (_, m, _) = ratios.select_nth_unstable_by(mid, f64::total_cmp);
        m.max(1.0)
    }
}

/// One frame's estimate of one cell: the per-point means of its moments, the variance of
/// its mean height and the offsets of its extremes from that mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Measurement {
    pub n: u32,
    /// Means of u, v, z, u², uv, v², uz, vz, z² (index 2 is the mean height, m).
    pub moments: [f64; 9],
    pub variance_m2: f64,
    pub min_offset_m: f32,
    pub max_offset_m: f32,
}

impl Measurement {
    /// From a frame's accumulator (n ≥ 1) and the sum of its points' height variances.
    /// Var(mean) = mean point variance (the sensor part, taken as fully correlated within
    /// a cell: neighbouring pixels share matching windows, so it does not average down)
    /// + spread / n (the standard error of the points' scatter), at least `floor_m2`.
    pub fn from_accum(acc: &CellAccum, variance_sum_m2: f64, floor_m2: f64) -> Self {
        let nf = f64::from(acc.n.max(1));
        let moments = acc.sums.map(|s| s / nf);
        let mean = moments[2];
        let spread = (moments[8] - mean * mean).max(0.0);
        let variance_m2 = (variance_sum_m2 / nf + spread / nf).max(floor_m2);
        Self {
            n: acc.n,
            moments,
            variance_m2,
            min_offset_m: (f64::from(acc.z_min) - mean) as f32,
            max_offset_m: (f64::from(acc.z_max) - mean) as f32,
        }
    }
}

/// What a measurement did to its cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// The cell had no estimate: it takes the measurement.
    New,
    /// Within the gate: Kalman-fused.
    Fused,
    /// Beyond the gate and higher: something appeared; the measurement replaces the cell.
    Replaced,
    /// Beyond the gate and lower: rejected, and the cell's variance widened so that a
    /// second frame agreeing with it passes the gate.
    Rejected,
}

/// A cell's fused state: the estimate behind its layers, in the same per-point moments
/// the evaluation reads, plus the Kalman variance of its height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FusedCell {
    /// Points behind the estimate; 0 = no estimate.
    pub n: u32,
    pub moments: [f64; 9],
    pub variance_m2: f64,
    pub min_offset_m: f32,
    pub max_offset_m: f32,
}

impl FusedCell {
    pub const EMPTY: FusedCell = FusedCell {
        n: 0,
        moments: [0.0; 9],
        variance_m2: f64::NAN,
        min_offset_m: 0.0,
        max_offset_m: 0.0,
    };

    fn take(m: &Measurement) -> Self {
        Self {
            n: m.n,
            moments: m.moments,
            variance_m2: m.variance_m2,
            min_offset_m: m.min_offset_m,
            max_offset_m: m.max_offset_m,
        }
    }

    /// The fused height, m.
    pub fn height_m(&self) -> f64 {
        self.moments[2]
    }

    /// Kalman update of the height with gain K = P/(P + R): h ← h + K(h_m − h), i.e.
    /// (R·h + P·h_m)/(P + R), and P ← P·R/(P + R). The other moments and the extremes'
    /// offsets take the same convex blend, so the cell stays one consistent accumulator.
    /// Gate: innovation δ with δ² > gate²·(P + R) is an outlier (see [`Outcome`]).
    pub fn update(&mut self, m: &Measurement, gate_sigma: f64) -> Outcome {
        if self.n == 0 {
            *self = Self::take(m);
            return Outcome::New;
        }
        let (p, r) = (self.variance_m2, m.variance_m2);
        let innovation = m.moments[2] - self.height_m();
        if innovation * innovation > gate_sigma * gate_sigma * (p + r) {
            if innovation > 0.0 {
                *self = Self::take(m);
                return Outcome::Replaced;
            }
            self.variance_m2 = p.max(innovation * innovation / (gate_sigma * gate_sigma));
            return Outcome::Rejected;
        }
        let k = p / (p + r);
        for (a, b) in self.moments.iter_mut().zip(&m.moments) {
            *a += k * (b - *a);
        }
        let kf = k as f32;
        self.min_offset_m += kf * (m.min_offset_m - self.min_offset_m);
        self.max_offset_m += kf * (m.max_offset_m - self.max_offset_m);
        self.variance_m2 = p * r / (p + r);
        self.n = self.n.saturating_add(m.n);
        Outcome::Fused
    }

    /// The accumulator the evaluation reads: n points with these per-point moments.
    pub fn accum(&self) -> CellAccum {
        if self.n == 0 {
            return CellAccum::EMPTY;
        }
        let nf = f64::from(self.n);
        let h = self.height_m();
        CellAccum {
            n: self.n,
            z_min: (h + f64::from(self.min_offset_m)) as f32,
            z_max: (h + f64::from(self.max_offset_m)) as f32,
            sums: self.moments.map(|v| v * nf),
        }
    }
}
