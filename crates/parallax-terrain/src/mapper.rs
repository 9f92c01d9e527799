//! The Stereo Mapper stage: [`TerrainMapper::map`] turns ground-frame points into a
//! [`TerrainMap`], reusing every buffer from frame to frame.

use crate::binning::{bin_points, CellAccum};
use crate::goodness::{fit_plane, goodness};
use crate::integral::{cell_moments, Moments, SummedAreaTable, CHANNELS};
use crate::map::{CellClass, ClassCounts, Layer, TerrainMap};
use crate::sliding::{sliding_2d, SlidingBuffers};
use crate::{GridGeometry, StepFrom, TerrainError, TerrainParams};

/// Builds terrain maps with fixed options; one per camera stream.
///
/// ```
/// use parallax_terrain::{TerrainMapper, TerrainParams, CellClass};
/// let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
/// // A flat floor, 4 points per 12.5 cm cell over 2 m × 2 m in front of the robot.
/// let pts: Vec<[f32; 3]> = (0..32 * 32)
///     .map(|i| [(i % 32) as f32 * 0.0625 - 1.0, (i / 32) as f32 * 0.0625 + 1.0, 0.0])
///     .collect();
/// let map = mapper.map(&pts);
/// assert_eq!(map.class_at(0.0, 2.0), Some(CellClass::Safe));
/// assert_eq!(map.class_at(0.0, 8.0), Some(CellClass::Unknown));
/// ```
#[derive(Clone, Debug)]
pub struct TerrainMapper {
    params: TerrainParams,
    geometry: GridGeometry,
    radius: usize,
    cells: Vec<CellAccum>,
    moments: Vec<Moments>,
    sat: SummedAreaTable,
    z_max_in: Vec<f32>,
    z_min_in: Vec<f32>,
    patch_max: Vec<f32>,
    patch_min: Vec<f32>,
    sliding: SlidingBuffers,
    map: TerrainMap,
}

impl TerrainMapper {
    /// A mapper for `params` (validated here).
    pub fn new(params: TerrainParams) -> Result<Self, TerrainError> {
        let geometry = params.geometry()?;
        Self::with_geometry(params, geometry)
    }

    /// A mapper over an explicit grid (the extent fields of `params` are ignored).
    pub fn with_geometry(
        params: TerrainParams,
        geometry: GridGeometry,
    ) -> Result<Self, TerrainError> {
        params.validate()?;
        let geometry = GridGeometry::new(
            geometry.cell_m,
            geometry.cols,
            geometry.rows,
            geometry.x_min_m,
            geometry.y_min_m,
        )?;
        let params = TerrainParams {
            cell_m: geometry.cell_m,
            ..params
        };
        let n = geometry.len();
        Ok(Self {
            radius: params.patch_radius_cells(),
            params,
            geometry,
            cells: vec![CellAccum::EMPTY; n],
            moments: vec![[0.0; CHANNELS]; n],
            sat: SummedAreaTable::default(),
            z_max_in: vec![0.0; n],
            z_min_in: vec![0.0; n],
            patch_max: vec![0.0; n],
            patch_min: vec![0.0; n],
            sliding: SlidingBuffers::default(),
            map: TerrainMap::new(geometry),
        })
    }

    /// The options in use.
    pub fn params(&self) -> &TerrainParams {
        &self.params
    }

    /// The grid.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Patch radius in cells (the patch is `2r + 1` cells square).
    pub fn patch_radius_cells(&self) -> usize {
        self.radius
    }

    /// The whole stage: [`bin`](Self::bin) then [`evaluate`](Self::evaluate). Points are
    /// in the ground frame (x right, y forward, z up, metres); non-finite points and
    /// points outside the grid are ignored.
    pub fn map(&mut self, points: &[[f32; 3]]) -> &TerrainMap {
        self.bin(points);
        self.evaluate()
    }

    /// Step 1: clears the cells and bins the points in one pass; returns how many fell
    /// inside the map.
    pub fn bin(&mut self, points: &[[f32; 3]]) -> usize {
        self.cells.fill(CellAccum::EMPTY);
        let n = bin_points(
            &self.geometry,
            points,
            self.params.max_height_m,
            &mut self.cells,
        );
        self.map.points_binned = n;
        n
    }

    /// Step 1 for several clouds (e.g. bands of one frame): adds without clearing.
    pub fn bin_more(&mut self, points: &[[f32; 3]]) -> usize {
        let n = bin_points(
            &self.geometry,
            points,
            self.params.max_height_m,
            &mut self.cells,
        );
        self.map.points_binned += n;
        n
    }

    /// Step 2: cell layers, summed-area tables, sliding max/min, plane fits, goodness
    /// and classes from the binned points.
    pub fn evaluate(&mut self) -> &TerrainMap {
        self.cell_layers();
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
        self.patch_layers();
        &self.map
    }

    /// The last map.
    pub fn last_map(&self) -> &TerrainMap {
        &self.map
    }

    fn cell_layers(&mut self) {
        let (cols, rows) = (self.geometry.cols, self.geometry.rows);
        let min_points = self.params.min_points;
        let means = self.params.step_from == StepFrom::CellMeans;
        let layers = &mut self.map.layers;
        for row in 0..rows {
            let row_from_near = rows - 1 - row;
            for col in 0..cols {
                let i = row * cols + col;
                let cell = &self.cells[i];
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

    fn patch_layers(&mut self) {
        let (cols, rows, r) = (self.geometry.cols, self.geometry.rows, self.radius);
        let cell_m = f64::from(self.geometry.cell_m);
        let min_points = self.params.min_points;
        let (safe_above, unsafe_below) = (self.params.safe_above, self.params.unsafe_below);
        let mut counts = ClassCounts::default();
        let layers = &mut self.map.layers;
        for row in 0..rows {
            let (r0, r1) = (row.saturating_sub(r), (row + r).min(rows - 1));
            for col in 0..cols {
                let i = row * cols + col;
                let (mut slope, mut rough, mut step, mut good) =
                    (f32::NAN, f32::NAN, f32::NAN, f32::NAN);
                if self.cells[i].n >= min_points {
                    let (c0, c1) = (col.saturating_sub(r), (col + r).min(cols - 1));
                    let fit = fit_plane(&self.sat.rect(c0, r0, c1, r1), cell_m);
                    step = self.patch_max[i] - self.patch_min[i];
                    if let Some(f) = fit {
                        slope = f.slope_deg;
                        rough = f.roughness_m;
                    }
                    good = goodness(fit, step, &self.params);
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
