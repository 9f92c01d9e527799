//! Step 2 of the Stereo Mapper, shared by [`TerrainMapper`](crate::TerrainMapper) and
//! [`FusedTerrainMap`](crate::FusedTerrainMap): per-cell accumulators → cell layers,
//! summed-area tables, sliding max/min, plane fits, goodness and classes.

use crate::binning::CellAccum;
use crate::goodness::{fit_plane, goodness_with_margins, Margins};
use crate::integral::{cell_moments, Moments, SummedAreaTable, CHANNELS};
use crate::map::{CellClass, ClassCounts, Layer, TerrainMap};
use crate::margins::PatchMargins;
use crate::reference::PatchReference;
use crate::sliding::{sliding_2d, SlidingBuffers};
use crate::{GridGeometry, StepFrom, TerrainParams};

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
    sliding: SlidingBuffers,
    pub map: TerrainMap,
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
            sliding: SlidingBuffers::default(),
            map: TerrainMap::new(geometry),
        }
    }

    /// Evaluates `cells` (one accumulator per grid cell, raster order) into the map;
    /// `sigma_m`, when given, is the standard deviation of each cell's mean height (m,
    /// same order; NaN or 0 = certain), and goodness takes it into account (the step
    /// with each extreme's own σ, see `margins`; slope and roughness with the patch's
    /// largest σ; then `goodness_with_margins`).
    pub fn evaluate(&mut self, cells: &[CellAccum], sigma_m: Option<&[f32]>) -> &TerrainMap {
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
        self.patch_layers(cells);
        &self.map
    }

    fn cell_layers(&mut self, cells: &[CellAccum]) {
        let (cols, rows) = (self.geometry.cols, self.geometry.rows);
        let min_points = self.params.min_points;
        let means = self.params.step_from != StepFrom::PointExtremes;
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
                    let nf = f64::from(n);
                    let mean = cell.sums[2] / nf;
                    let var = (cell.sums[8] / nf - mean * mean).max(0.0);
                    layers[Layer::MinHeight.slot()][i] = cell.z_min;
                    layers[Layer::MaxHeight.slot()][i] = cell.z_max;
                    layers[Layer::MeanHeight.slot()][i] = mean as f32;
                    layers[Layer::Variance.slot()][i] = var as f32;
                }
                if n >= min_points {
                    self.moments[i] = cell_moments(cell, col, row_from_near);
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

    fn patch_layers(&mut self, cells: &[CellAccum]) {
        let (cols, rows, r) = (self.geometry.cols, self.geometry.rows, self.radius);
        let cell_m = f64::from(self.geometry.cell_m);
        let min_points = self.params.min_points;
        let (safe_above, unsafe_below) = (self.params.safe_above, self.params.unsafe_below);
        let (side, k) = (2 * r + 1, self.params.uncertainty_sigmas);
        let median_ref = self.params.step_from == StepFrom::MedianReference;
        let mut counts = ClassCounts::default();
        let layers = &mut self.map.layers;
        for row in 0..rows {
            let (r0, r1) = (row.saturating_sub(r), (row + r).min(rows - 1));
            for col in 0..cols {
                let i = row * cols + col;
                let (mut slope, mut rough, mut step, mut good) =
                    (f32::NAN, f32::NAN, f32::NAN, f32::NAN);
                if cells[i].n >= min_points {
                    let (c0, c1) = (col.saturating_sub(r), (col + r).min(cols - 1));
                    let fit = fit_plane(&self.sat.rect(c0, r0, c1, r1), cell_m);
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
                        Margins {
                            step_m: step - step_lo,
                            step_up_m: step_hi - step,
                            ..Margins::from_height_sigma(
                                sigma,
                                side,
                                self.geometry.cell_m,
                                slope,
                                k,
                            )
                        }
                    } else {
                        Margins::default()
                    };
                    good = goodness_with_margins(fit, step, &margins, &self.params);
                }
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
}
