//! Step 2 of the Stereo Mapper, shared by [`TerrainMapper`](crate::TerrainMapper) and
//! [`FusedTerrainMap`](crate::FusedTerrainMap): per-cell accumulators → cell layers,
//! summed-area tables, sliding max/min, plane fits, goodness and classes.

use crate::binning::CellAccum;
use crate::goodness::{fit_plane, goodness_with_margins, gradient_sigma_per_height, Margins};
use crate::integral::{cell_moments, mean_moments, Moments, SummedAreaTable, CHANNELS};
use crate::map::{CellClass, ClassCounts, Layer, TerrainMap};
use crate::margins::PatchMargins;
use crate::reference::PatchReference;
use crate::sliding::{sliding_2d, SlidingBuffers};
use crate::{GridGeometry, PlaneFrom, StepFrom, TerrainParams};

/// The buffers of the evaluation, allocated once per grid.
#[derive(Clone, Debug)]
pub(crate) struct Evaluator {
    pub params: TerrainParams,
    pub geometry: GridGeometry,
    pub radius: usize,
    moments: Vec<Moments>,
    sat: SummedAreaTable,
    z_max_in: Vec<f32>,
    z_min_in: Vec<f32>,
    patch_max: Vec<f32>,
    patch_min: Vec<f32>,
    /// The uncertainty's patch bounds, valid when `uncertain`.
    margins: PatchMargins,
    uncertain: bool,
    /// The patch median reference, filled for `StepFrom::MedianReference`.
    reference: PatchReference,
    /// Cells left unknown whatever their count (`TerrainParams::min_count_fraction`).
    excluded: Vec<bool>,
    /// Per cell, how far (m, along the ray) a nearer surface's disparity may spread
    /// towards the camera (`TerrainParams::edge_smear_px`); filled by the mapper for
    /// single stereo frames, empty otherwise.
    pub smear_m: Vec<f32>,
    /// Per cell, the factor (≤ 1) its points' deviations from its mean are shrunk by in
    /// the plane fit (`TerrainParams::spread_cap`); filled by the mapper for single
    /// stereo frames, empty otherwise (no shrink).
    pub spread_shrink: Vec<f32>,
    sliding: SlidingBuffers,
    pub map: TerrainMap,
}

/// `cell` with its points' height deviations from their mean scaled by `f`: the mean,
/// count and in-cell positions are kept; the variance becomes f² times, the height's
/// covariances with u and v f times.
fn shrunk(cell: &CellAccum, f: f64) -> CellAccum {
    let n = f64::from(cell.n);
    let [su, sv, sz, suu, suv, svv, suz, svz, _] = cell.sums;
    let (mz, var) = cell.mean_and_spread();
    let cov_u = suz / n - (su / n) * mz;
    let cov_v = svz / n - (sv / n) * mz;
    CellAccum {
        sums: [
            su,
            sv,
            sz,
            suu,
            suv,
            svv,
            n * ((su / n) * mz + f * cov_u),
            n * ((sv / n) * mz + f * cov_v),
            n * (mz * mz + f * f * var),
        ],
        ..*cell
    }
}

impl Evaluator {
    /// Buffers for `geometry` (already validated, as are `params`).
    pub fn new(params: TerrainParams, geometry: GridGeometry) -> Self {
        let n = geometry.len();
        Self {
            radius: params.patch_radius_cells(),
            params,
            geometry,
            moments: vec![[0.0; CHANNELS]; n],
            sat: SummedAreaTable::default(),
            z_max_in: vec![0.0; n],
            z_min_in: vec![0.0; n],
            patch_max: vec![0.0; n],
            patch_min: vec![0.0; n],
            margins: PatchMargins::default(),
            uncertain: false,
            reference: PatchReference::default(),
            excluded: vec![false; n],
            smear_m: Vec::new(),
            spread_shrink: Vec::new(),
            sliding: SlidingBuffers::default(),
            map: TerrainMap::new(geometry),
        }
    }

    /// Evaluates `cells` (one accumulator per grid cell, raster order) into the map;
    /// `sigma_m`, when given, is the standard deviation of each cell's mean height (m,
    /// same order; NaN or 0 = certain), and goodness takes it into account (the step
    /// with each extreme's own σ, see `margins`; slope and roughness with the patch's
    /// largest σ; then `goodness_with_margins`).
    ///
    /// `position_m`, when given (single stereo frames), is each cell's horizontal
    /// position σ along the ray from the camera at the origin (m, NaN = none): with
    /// `TerrainParams::position_sigmas` k_pos > 0, a cell found unsafe is unknown instead
    /// unless it is also unsafe over its patch shrunk by k_pos·σ_pos along the ray (see
    /// [`Self::unsafe_when_shrunk`]; with `TerrainParams::edge_smear_px` > 0 the far side
    /// also shrinks by `smear_m`).
    ///
    /// `excluded`, when given, marks cells that are unknown whatever their count (too
    /// sparse for what the camera sees there, `TerrainParams::min_count_fraction`).
    pub fn evaluate(
        &mut self,
        cells: &[CellAccum],
        sigma_m: Option<&[f32]>,
        position_m: Option<&[f32]>,
        excluded: Option<&[bool]>,
    ) -> &TerrainMap {
        match excluded {
            Some(e) if e.len() == self.excluded.len() => self.excluded.copy_from_slice(e),
            _ => self.excluded.fill(false),
        }
        self.cell_layers(cells);
        self.uncertain = false;
        if let (true, Some(sigma)) = (self.params.uncertainty_sigmas > 0.0, sigma_m) {
            let dims = (self.geometry.cols, self.geometry.rows, self.radius);
            self.margins.compute(
                &self.z_max_in,
                &self.z_min_in,
                sigma,
                self.params.uncertainty_sigmas,
                dims,
                &mut self.sliding,
            );
            self.uncertain = true;
        }
        if self.params.step_from == StepFrom::MedianReference {
            let dims = (self.geometry.cols, self.geometry.rows, self.radius);
            let sigma = if self.uncertain { sigma_m } else { None };
            self.reference.compute(&self.z_max_in, sigma, dims);
        }
        self.sat
            .build(&self.moments, self.geometry.cols, self.geometry.rows);
        let (cols, rows, r) = (self.geometry.cols, self.geometry.rows, self.radius);
        sliding_2d(
            &self.z_max_in,
            cols,
            rows,
            r,
            true,
            &mut self.sliding,
            &mut self.patch_max,
        );
        sliding_2d(
            &self.z_min_in,
            cols,
            rows,
            r,
            false,
            &mut self.sliding,
            &mut self.patch_min,
        );
        let position = position_m
            .filter(|_| self.params.position_sigmas > 0.0 || self.params.edge_smear_px > 0.0);
        self.patch_layers(cells, position);
        &self.map
    }

    fn cell_layers(&mut self, cells: &[CellAccum]) {
        let (cols, rows) = (self.geometry.cols, self.geometry.rows);
        let min_points = self.params.min_points;
        let means = self.params.step_from != StepFrom::PointExtremes;
        let plane_means = self.params.plane_from == PlaneFrom::CellMeans;
        let layers = &mut self.map.layers;
        for row in 0..rows {
            let row_from_near = rows - 1 - row;
            for col in 0..cols {
                let i = row * cols + col;
                let cell = &cells[i];
                let n = cell.n;
                layers[Layer::Count.slot()][i] = n as f32;
                if n == 0 {
                    for l in [
                        Layer::MinHeight,
                        Layer::MaxHeight,
                        Layer::MeanHeight,
                        Layer::Variance,
                    ] {
                        layers[l.slot()][i] = f32::NAN;
                    }
                } else {
                    let (mean, var) = cell.mean_and_spread();
                    layers[Layer::MinHeight.slot()][i] = cell.z_min;
                    layers[Layer::MaxHeight.slot()][i] = cell.z_max;
                    layers[Layer::MeanHeight.slot()][i] = mean as f32;
                    layers[Layer::Variance.slot()][i] = var as f32;
                }
                if n >= min_points && !self.excluded[i] {
                    self.moments[i] = if plane_means {
                        mean_moments(cell.sums[2] / f64::from(n), col, row_from_near)
                    } else {
                        match self.spread_shrink.get(i).filter(|f| **f < 1.0) {
                            Some(&f) => {
                                cell_moments(&shrunk(cell, f64::from(f)), col, row_from_near)
                            }
                            None => cell_moments(cell, col, row_from_near),
                        }
                    };
                    if means {
                        let mean = (cell.sums[2] / f64::from(n)) as f32;
                        self.z_max_in[i] = mean;
                        self.z_min_in[i] = mean;
                    } else {
                        self.z_max_in[i] = cell.z_max;
                        self.z_min_in[i] = cell.z_min;
                    }
                } else {
                    self.moments[i] = [0.0; CHANNELS];
                    self.z_max_in[i] = f32::NEG_INFINITY;
                    self.z_min_in[i] = f32::INFINITY;
                }
            }
        }
    }

    fn patch_layers(&mut self, cells: &[CellAccum], position: Option<&[f32]>) {
        let (cols, rows, r) = (self.geometry.cols, self.geometry.rows, self.radius);
        let cell_m = f64::from(self.geometry.cell_m);
        let min_points = self.params.min_points;
        let (safe_above, unsafe_below) = (self.params.safe_above, self.params.unsafe_below);
        let (side, k) = (2 * r + 1, self.params.uncertainty_sigmas);
        let median_ref = self.params.step_from == StepFrom::MedianReference;
        let mut counts = ClassCounts::default();
        for row in 0..rows {
            let (r0, r1) = (row.saturating_sub(r), (row + r).min(rows - 1));
            for col in 0..cols {
                let i = row * cols + col;
                let (mut slope, mut rough, mut step, mut good) =
                    (f32::NAN, f32::NAN, f32::NAN, f32::NAN);
                if cells[i].n >= min_points && !self.excluded[i] {
                    let (c0, c1) = (col.saturating_sub(r), (col + r).min(cols - 1));
                    let patch = self.sat.rect(c0, r0, c1, r1);
                    let fit = fit_plane(&patch, cell_m);
                    step = self.patch_max[i] - self.patch_min[i];
                    let reference = median_ref.then(|| {
                        let (m, s) = (self.reference.median[i], self.reference.sigma[i]);
                        (m, k * s)
                    });
                    if let Some((m, _)) = reference {
                        step = (self.patch_max[i] - m).max(m - self.patch_min[i]);
                    }
                    if let Some(f) = fit {
                        slope = f.slope_deg;
                        rough = f.roughness_m;
                    }
                    let margins = if self.uncertain {
                        let (sigma, mut step_lo, mut step_hi) = self.margins.at(i);
                        if let Some((m, km)) = reference {
                            let [top_lo, bottom_lo, top_hi, bottom_hi] = self.margins.extremes(i);
                            step_lo = ((top_lo - (m + km)).max((m - km) - bottom_lo)).max(0.0);
                            step_hi = (top_hi - (m - km)).max((m + km) - bottom_hi);
                        }
                        self.patch_margins(&patch, sigma, side, slope, step, (step_lo, step_hi))
                    } else {
                        Margins::default()
                    };
                    good = goodness_with_margins(fit, step, &margins, &self.params);
                    if let Some(pos) = position {
                        if good < unsafe_below && !self.unsafe_when_shrunk(i, pos[i]) {
                            good = f32::NAN;
                        }
                    }
                }
                let layers = &mut self.map.layers;
                layers[Layer::Slope.slot()][i] = slope;
                layers[Layer::Roughness.slot()][i] = rough;
                layers[Layer::Step.slot()][i] = step;
                layers[Layer::Goodness.slot()][i] = good;
                let class = CellClass::from_goodness(good, safe_above, unsafe_below);
                self.map.classes[i] = class;
                counts.add(class);
            }
        }
        self.map.counts = counts;
    }

    /// The uncertainty margins of a patch (moments `patch`, `side` cells a side, cell
    /// height σ `sigma`, slope `slope_deg`): the step's own margins from its range
    /// `step_lo..step_hi` around `step`, the height σ's slope and roughness margins, and
    /// with cell-mean planes the fitted slope's margin.
    fn patch_margins(
        &self,
        patch: &Moments,
        sigma: f32,
        side: usize,
        slope_deg: f32,
        step: f32,
        (step_lo, step_hi): (f32, f32),
    ) -> Margins {
        let (cell_m, k) = (self.geometry.cell_m, self.params.uncertainty_sigmas);
        let m = Margins {
            step_m: step - step_lo,
            step_up_m: step_hi - step,
            ..Margins::from_height_sigma(sigma, side, cell_m, slope_deg, k)
        };
        if self.params.plane_from == PlaneFrom::CellMeans {
            let per_height = gradient_sigma_per_height(patch);
            m.with_fitted_slope(sigma, per_height, cell_m, slope_deg, k)
        } else {
            m
        }
    }

    /// Whether cell `i` (already found unsafe over its patch) is unsafe over its patch
    /// shrunk along the ray by its position margin k_pos·σ_pos (`position_m`, m): the
    /// ray from the camera's foot (the origin) to the cell centre has direction
    /// (x, y)/d, so the patch loses round(k_pos·σ_pos·|x|/d / cell) columns and
    /// round(k_pos·σ_pos·|y|/d / cell) rows on each side (never below the cell itself).
    /// Content that may belong to a neighbour within its position uncertainty (a rock's
    /// surface shifted into the ground cells in front of it) then no longer makes the
    /// step, slope or roughness. The same statistics, margins and rule as the full patch.
    fn unsafe_when_shrunk(&self, i: usize, position_m: f32) -> bool {
        let g = &self.geometry;
        let (cols, rows, r) = (g.cols, g.rows, self.radius);
        let (row, col) = (i / cols, i % cols);
        let (x, y) = g.cell_centre(col, row);
        let d = x.hypot(y);
        if d <= 0.0 {
            return true;
        }
        // a cell without a position σ (no lever: its mean at or above the camera) keeps
        // its near side; the edge smear below still applies
        let reach = if position_m.is_finite() && position_m > 0.0 {
            self.params.position_sigmas * position_m / (d * g.cell_m)
        } else {
            0.0
        };
        let cells_of = |v: f32, reach: f32| (v.abs() * reach).round().min(r as f32) as usize;
        let (rr, rc) = (r - cells_of(y, reach), r - cells_of(x, reach));
        // The far side (away from the camera) also loses the edge smear's reach: a
        // nearer surface's disparity spread towards the camera puts a farther rock's
        // content into the far cells of a ground patch in front of it.
        let smear = self.smear_m.get(i).copied().unwrap_or(0.0);
        let far_reach = if smear.is_finite() && smear > 0.0 {
            smear / (d * g.cell_m)
        } else {
            0.0
        };
        let (fr, fc) = (
            rr.saturating_sub(cells_of(y, far_reach)),
            rc.saturating_sub(cells_of(x, far_reach)),
        );
        if rr == r && rc == r && fr == r && fc == r {
            return true;
        }
        // Rows grow towards the camera for y > 0 (row 0 is the far edge) and away from it
        // behind the camera's foot; columns grow with x.
        let (r0, r1) = if y >= 0.0 {
            (row.saturating_sub(fr), (row + rr).min(rows - 1))
        } else {
            (row.saturating_sub(rr), (row + fr).min(rows - 1))
        };
        let (c0, c1) = if x >= 0.0 {
            (col.saturating_sub(rc), (col + fc).min(cols - 1))
        } else {
            (col.saturating_sub(fc), (col + rc).min(cols - 1))
        };
        let (mut top, mut bottom) = (f32::NEG_INFINITY, f32::INFINITY);
        let mut ext = [
            f32::NEG_INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::INFINITY,
        ];
        let mut sigma = f32::NEG_INFINITY;
        for rr in r0..=r1 {
            for cc in c0..=c1 {
                let j = rr * cols + cc;
                top = top.max(self.z_max_in[j]);
                bottom = bottom.min(self.z_min_in[j]);
                if self.uncertain {
                    let m = &self.margins.inputs;
                    sigma = sigma.max(m[0][j]);
                    ext[0] = ext[0].max(m[1][j]);
                    ext[1] = ext[1].min(m[2][j]);
                    ext[2] = ext[2].max(m[3][j]);
                    ext[3] = ext[3].min(m[4][j]);
                }
            }
        }
        let k = self.params.uncertainty_sigmas;
        let median = (self.params.step_from == StepFrom::MedianReference)
            .then(|| (self.reference.median[i], k * self.reference.sigma[i]));
        let step = match median {
            Some((m, _)) => (top - m).max(m - bottom),
            None => top - bottom,
        };
        let patch = self.sat.rect(c0, r0, c1, r1);
        let fit = fit_plane(&patch, f64::from(g.cell_m));
        let margins = if self.uncertain {
            let [top_lo, bottom_lo, top_hi, bottom_hi] = ext;
            let (step_lo, step_hi) = match median {
                Some((m, km)) => (
                    ((top_lo - (m + km)).max((m - km) - bottom_lo)).max(0.0),
                    (top_hi - (m - km)).max((m + km) - bottom_hi),
                ),
                None => ((top_lo - bottom_lo).max(0.0), top_hi - bottom_hi),
            };
            let slope = fit.map_or(f32::NAN, |f| f.slope_deg);
            let sigma = if sigma.is_finite() { sigma } else { 0.0 };
            let side = rr.min(rc) + fr.min(fc) + 1;
            self.patch_margins(&patch, sigma, side, slope, step, (step_lo, step_hi))
        } else {
            Margins::default()
        };
        goodness_with_margins(fit, step, &margins, &self.params) < self.params.unsafe_below
    }
}
