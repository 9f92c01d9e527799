//! The Stereo Mapper stage: [`TerrainMapper::map`] turns ground-frame points into a
//! [`TerrainMap`], reusing every buffer from frame to frame.

use crate::binning::{bin_points, bin_variance_sums, CellAccum};
use crate::evaluate::Evaluator;
use crate::map::TerrainMap;
use crate::ray_slope::widen_for_range_error;
use crate::{GridGeometry, HeightVariance, TerrainError, TerrainParams};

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
    cells: Vec<CellAccum>,
    /// Σ of the points' height variances per cell (m²), and the cells' σ (m).
    variance_sums: Vec<f64>,
    sigma: Vec<f32>,
    /// Horizontal position σ of each cell's content along the ray (m), and whether the
    /// last frame had it (stereo error model only).
    position: Vec<f32>,
    with_position: bool,
    /// Cells holding too few points for what the camera sees there
    /// (`TerrainParams::min_count_fraction`), and whether the last frame had them.
    sparse: Vec<bool>,
    with_sparse: bool,
    /// Whether the binned points came with variances.
    with_variance: bool,
    /// Observed / modelled spread ratios of the known cells (scratch) and the last scale.
    ratios: Vec<f64>,
    noise_scale: f64,
    /// Scratch of the slope range-error widening.
    widen: Vec<f32>,
    /// Scratch of the spread cap: per cell its mean and whether it is one surface.
    levels: Vec<(f64, bool)>,
    eval: Evaluator,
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
        let (params, geometry) = checked_grid(params, geometry)?;
        Ok(Self {
            cells: vec![CellAccum::EMPTY; geometry.len()],
            variance_sums: vec![0.0; geometry.len()],
            sigma: vec![0.0; geometry.len()],
            position: vec![f32::NAN; geometry.len()],
            with_position: false,
            sparse: vec![false; geometry.len()],
            with_sparse: false,
            with_variance: false,
            ratios: Vec::new(),
            noise_scale: 1.0,
            widen: Vec::new(),
            levels: Vec::new(),
            eval: Evaluator::new(params, geometry),
        })
    }

    /// The options in use.
    pub fn params(&self) -> &TerrainParams {
        &self.eval.params
    }

    /// The grid.
    pub fn geometry(&self) -> &GridGeometry {
        &self.eval.geometry
    }

    /// Patch radius in cells (the patch is `2r + 1` cells square).
    pub fn patch_radius_cells(&self) -> usize {
        self.eval.radius
    }

    /// The whole stage: [`bin`](Self::bin) then [`evaluate`](Self::evaluate). Points are
    /// in the ground frame (x right, y forward, z up, metres); non-finite points and
    /// points outside the grid are ignored.
    pub fn map(&mut self, points: &[[f32; 3]]) -> &TerrainMap {
        self.bin(points);
        self.evaluate()
    }

    /// The whole stage with each point's height variance (m²): the cells' height
    /// uncertainty enters goodness (`TerrainParams::uncertainty_sigmas`). A cell's σ² is
    /// its points' mean variance (the sensor part, taken as fully correlated within a
    /// cell), times the frame's noise scale s² = max(1, median over known cells of
    /// (height spread in the cell) / (the model's point variance there)): a sensor
    /// noisier than its model shows as scatter on the flat ground most cells are, while
    /// the scatter at a rock's edge (terrain, not error) does not move the median.
    /// With the stereo model and `TerrainParams::slope_range_error`, each σ is then
    /// widened by the height error the points' range error makes where the cell means
    /// slope along the ray (a rock's flank, shifted towards the camera, raises the cells
    /// in front of it; see the `ray_slope` module).
    /// With the stereo model and `TerrainParams::position_sigmas` > 0, each cell also
    /// gets the horizontal σ of its content's position along the ray, σ·d/(H − z̄) (d
    /// the cell centre's distance from the camera's foot, z̄ its mean height; in
    /// quadrature with the matcher's support window when the noise has one,
    /// [`StereoHeightNoise::with_support_window`](crate::StereoHeightNoise::with_support_window)): an
    /// unsafe cell that is not unsafe over its patch shrunk by k_pos of that σ along the
    /// ray is unknown (a rock's surface shifted into the ground in front of it).
    /// With `TerrainParams::edge_smear_px` E > 0 the far side of that patch also shrinks
    /// by the ground length of E image rows,
    /// [`StereoHeightNoise::ground_length_of_rows_m`](crate::StereoHeightNoise::ground_length_of_rows_m)
    /// (a nearer surface's disparity spread towards the camera by the matcher's window);
    /// with `TerrainParams::edge_smear_scaled`, E·s rows, s the frame's noise scale.
    /// With the stereo model and `TerrainParams::min_count_fraction` > 0, a cell holding
    /// fewer points than that fraction of what the camera sees of level ground there
    /// ([`StereoHeightNoise::ground_pixels_per_m2`](crate::StereoHeightNoise::ground_pixels_per_m2)
    /// × the cell's area) is unknown and left out of every patch (mostly occluded; its
    /// points strays of a depth edge).
    /// With the stereo model and `TerrainParams::spread_cap` > 0, a cell that scatters
    /// more than one surface and lies below every single-surface neighbour has its spread
    /// shrunk before the plane fit (see [`TerrainParams::spread_cap`](crate::TerrainParams::spread_cap)).
    /// Errors only when per-point variances do not match the points in number.
    pub fn map_with_variance(
        &mut self,
        points: &[[f32; 3]],
        variance: HeightVariance<'_>,
    ) -> Result<&TerrainMap, TerrainError> {
        if let HeightVariance::PerPoint(v) = variance {
            if v.len() != points.len() {
                return Err(TerrainError::VarianceCount {
                    variances: v.len(),
                    points: points.len(),
                });
            }
        }
        self.bin(points);
        let (g, cap) = (self.eval.geometry, self.eval.params.max_height_m);
        bin_variance_sums(&g, points, variance, cap, &mut self.variance_sums);
        // The sensor may be noisier than the model: scale the model's variances by the
        // median (over known cells) of the observed height spread in a cell against the
        // model's point variance there, never below 1.
        self.ratios.clear();
        for (c, v) in self.cells.iter().zip(&self.variance_sums) {
            if c.n >= self.eval.params.min_points && *v > 0.0 {
                let (_, spread) = c.mean_and_spread();
                self.ratios.push(spread / (v / f64::from(c.n)));
            }
        }
        let scale = if self.ratios.is_empty() {
            1.0
        } else {
            let mid = self.ratios.len() / 2;
            let (_, m, _) = self.ratios.select_nth_unstable_by(mid, f64::total_cmp);
            m.max(1.0)
        };
        self.noise_scale = scale.sqrt();
        for ((s, c), v) in self
            .sigma
            .iter_mut()
            .zip(&self.cells)
            .zip(&self.variance_sums)
        {
            *s = if c.n == 0 {
                f32::NAN
            } else {
                let n = f64::from(c.n);
                let scatter = if self.eval.params.cell_scatter {
                    c.mean_and_spread().1 / n
                } else {
                    0.0
                };
                (scale * v / n + scatter).sqrt() as f32
            };
        }
        if let HeightVariance::Stereo(noise) = variance {
            // The vertical error σ_h of a point moves it along its ray by σ_h·d/(H − z)
            // horizontally: the cell's σ (its points' σ_h, scaled) at the cell centre.
            let h = f64::from(noise.camera_height_m());
            for (i, p) in self.position.iter_mut().enumerate() {
                let c = &self.cells[i];
                let (x, y) = g.cell_centre(i % g.cols, i / g.cols);
                let d = f64::from(x).hypot(f64::from(y));
                let lever = if c.n > 0 {
                    h - c.sums[2] / f64::from(c.n)
                } else {
                    0.0
                };
                *p = if lever > 0.0 {
                    let noise_part = f64::from(self.sigma[i]) * d / lever;
                    let support = f64::from(noise.support_position_sigma_m(d as f32, lever as f32));
                    noise_part.hypot(support) as f32
                } else {
                    f32::NAN
                };
            }
            self.with_position = true;
            let rows = if self.eval.params.edge_smear_scaled {
                // the matcher's smear grows with the frame's noise (round 7)
                self.eval.params.edge_smear_px * self.noise_scale as f32
            } else {
                self.eval.params.edge_smear_px
            };
            self.eval.smear_m.clear();
            if rows > 0.0 {
                for (i, c) in self.cells.iter().enumerate() {
                    let (x, y) = g.cell_centre(i % g.cols, i / g.cols);
                    let lever = if c.n > 0 {
                        (h - c.sums[2] / f64::from(c.n)) as f32
                    } else {
                        h as f32
                    };
                    let d = x.hypot(y);
                    self.eval
                        .smear_m
                        .push(noise.ground_length_of_rows_m(rows, d, lever));
                }
            }
        }
        let fraction = self.eval.params.min_count_fraction;
        if let (HeightVariance::Stereo(noise), true) = (variance, fraction > 0.0) {
            // Fewer points than a fraction of what the camera sees of level ground
            // there: mostly occluded, its points strays of a depth edge.
            let area = g.cell_m * g.cell_m;
            for (i, s) in self.sparse.iter_mut().enumerate() {
                let c = &self.cells[i];
                *s = c.n > 0 && {
                    let (x, y) = g.cell_centre(i % g.cols, i / g.cols);
                    let z = (c.sums[2] / f64::from(c.n)) as f32;
                    let expect = area * noise.ground_pixels_per_m2([x, y, z]);
                    (c.n as f32) < fraction * expect
                };
            }
            self.with_sparse = true;
        }
        let cap = self.eval.params.spread_cap;
        if let (HeightVariance::Stereo(_), true) = (variance, cap > 0.0) {
            self.spread_shrink(cap, scale);
        }
        if let (HeightVariance::Stereo(noise), true) =
            (variance, self.eval.params.slope_range_error)
        {
            widen_for_range_error(
                &mut self.sigma,
                &self.cells,
                &g,
                self.eval.params.min_points,
                noise.camera_height_m(),
                &mut self.widen,
            );
        }
        self.with_variance = true;
        Ok(self.evaluate())
    }

    /// `TerrainParams::spread_cap` c: per cell, the factor its height deviations are
    /// shrunk by so that its variance is at most (model point variance × `scale`) +
    /// (c·R/2)² (the largest spread a mix of two levels R apart can have, times c), for
    /// a cell that scatters more than one surface does and lies below every
    /// single-surface cell of its 3 × 3 neighbourhood, R from its mean to the highest of
    /// them; 1 elsewhere.
    fn spread_shrink(&mut self, cap: f32, scale: f64) {
        let g = self.eval.geometry;
        let min_points = self.eval.params.min_points;
        let sparse = self.with_sparse;
        // per known cell: its mean, and whether its points scatter as one surface does
        // (variance within 2² times the model's point variance, scaled)
        let mut levels = std::mem::take(&mut self.levels);
        levels.clear();
        levels.extend(
            self.cells
                .iter()
                .zip(&self.variance_sums)
                .enumerate()
                .map(|(i, (c, v))| {
                    if c.n >= min_points && !(sparse && self.sparse[i]) {
                        let (mean, var) = c.mean_and_spread();
                        (mean, var <= 4.0 * scale * v / f64::from(c.n))
                    } else {
                        (f64::NAN, false)
                    }
                }),
        );
        let cells = &levels;
        let shrink = &mut self.eval.spread_shrink;
        shrink.clear();
        shrink.resize(g.len(), 1.0);
        for row in 0..g.rows {
            for col in 0..g.cols {
                let i = row * g.cols + col;
                let (mean, one_surface) = cells[i];
                if !mean.is_finite() || one_surface {
                    continue;
                }
                // the lowest and highest level of the single-surface neighbours
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for rr in row.saturating_sub(1)..=(row + 1).min(g.rows - 1) {
                    for cc in col.saturating_sub(1)..=(col + 1).min(g.cols - 1) {
                        let (m, clean) = cells[rr * g.cols + cc];
                        if clean {
                            lo = lo.min(m);
                            hi = hi.max(m);
                        }
                    }
                }
                // only a cell below every single-surface level around it: a raised
                // surface whose cell holds strays from under it (its pixels given the
                // background's disparity, placed farther and lower)
                // (none clean around it: nothing to compare with)
                if !lo.is_finite() || mean >= lo {
                    continue;
                }
                let c = &self.cells[i];
                let n = f64::from(c.n);
                let (_, var) = c.mean_and_spread();
                let half = f64::from(cap) * (hi - mean) / 2.0;
                let most = scale * self.variance_sums[i] / n + half * half;
                if var > most && var > 0.0 {
                    shrink[i] = (most / var).sqrt() as f32;
                }
            }
        }
        self.levels = levels;
    }

    /// Step 1: clears the cells and bins the points in one pass; returns how many fell
    /// inside the map.
    pub fn bin(&mut self, points: &[[f32; 3]]) -> usize {
        self.cells.fill(CellAccum::EMPTY);
        self.eval.map.points_binned = 0;
        self.bin_more(points)
    }

    /// Step 1 for several clouds (e.g. bands of one frame): adds without clearing. What the
    /// last [`map_with_variance`](Self::map_with_variance) derived from its points (their σ,
    /// position margins, edge smear, sparse cells) no longer describes the cells, so the
    /// next [`evaluate`](Self::evaluate) goes without it.
    pub fn bin_more(&mut self, points: &[[f32; 3]]) -> usize {
        self.with_variance = false;
        self.with_position = false;
        self.eval.smear_m.clear();
        self.eval.spread_shrink.clear();
        self.with_sparse = false;
        let n = bin_points(
            &self.eval.geometry,
            points,
            self.eval.params.max_height_m,
            &mut self.cells,
        );
        self.eval.map.points_binned += n;
        n
    }

    /// Step 2: cell layers, summed-area tables, sliding max/min, plane fits, goodness
    /// and classes from the binned points.
    pub fn evaluate(&mut self) -> &TerrainMap {
        let sigma = self.with_variance.then_some(self.sigma.as_slice());
        let position = self.with_position.then_some(self.position.as_slice());
        let sparse = self.with_sparse.then_some(self.sparse.as_slice());
        self.eval.evaluate(&self.cells, sigma, position, sparse)
    }

    /// √s² of the last [`map_with_variance`](Self::map_with_variance): how much noisier
    /// than its model the frame looked (1 at most as noisy).
    pub fn noise_scale(&self) -> f64 {
        self.noise_scale
    }

    /// σ of each cell's mean height from the last [`map_with_variance`](Self::map_with_variance), m
    /// (NaN for empty cells); `None` after points without variances.
    pub fn height_sigma_m(&self) -> Option<&[f32]> {
        self.with_variance.then_some(self.sigma.as_slice())
    }

    /// The last map.
    pub fn last_map(&self) -> &TerrainMap {
        &self.eval.map
    }
}

/// Validates `params` and `geometry` together; the params take the grid's cell side.
pub(crate) fn checked_grid(
    params: TerrainParams,
    geometry: GridGeometry,
) -> Result<(TerrainParams, GridGeometry), TerrainError> {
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
    Ok((params, geometry))
}
