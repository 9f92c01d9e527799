//! Maps fused over a drive: [`FusedTerrainMap`] keeps one grid in a fixed frame (the
//! first frame's ground frame, x right, y forward, z up) and folds each frame's points
//! into it through the frame's pose, as ETH `elevation_mapping` does: per cell a height
//! mean and variance updated by a Kalman step, with a Mahalanobis outlier gate.
//!
//! Per frame and cell the measurement is the frame's cell mean h_m with variance
//! R = (mean point variance) + spread/n (see `fusion_grid::Measurement`); against the
//! estimate (h, P) its innovation δ = h_m − h is tested as δ² > gate²·(P + R):
//! - inside the gate: h ← (R·h + P·h_m)/(P + R), P ← P·R/(P + R);
//! - beyond it and **higher**: the measurement replaces the cell — an obstacle that
//!   appeared must show at once, a robot may not average it away;
//! - beyond it and **lower**: rejected and counted, and P widened to δ²/gate², so a second
//!   frame that agrees with the lower height passes the gate (a phantom bump, or a cell
//!   first seen at grazing range, is corrected after one confirmation).
//!
//! Evaluation is the single-frame mapper's (same layers, same files): each fused cell is
//! handed to it as an accumulator of n points with the fused per-point moments.

use std::path::{Path, PathBuf};

use parallax_geometry::RigidTransform;
use parallax_image::{write_pfm, FloatImage};

use crate::binning::CellAccum;
use crate::evaluate::Evaluator;
use crate::fusion_grid::{FrameBins, FrameCell, FusedCell, Measurement, Outcome};
use crate::mapper::checked_grid;
use crate::output::{tidy, write_map_files_with};
use crate::{
    FusionParams, FusionStats, GridGeometry, HeightVariance, MapFiles, RenderOptions, TerrainError,
    TerrainMap, TerrainParams,
};

/// Where [`FusedTerrainMap::write_files`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct FusedMapFiles {
    /// The single-frame files (map.png, goodness/elevation/count PFM, map.json).
    pub map: MapFiles,
    /// `variance.pfm`: the fused height variance per cell, m² (inf = no estimate).
    pub variance_pfm: PathBuf,
}

/// A terrain map fused over frames, in the first frame's ground frame.
///
/// ```
/// use parallax_geometry::RigidTransform;
/// use parallax_terrain::{CellClass, FusedTerrainMap, FusionParams, HeightVariance, TerrainParams};
/// let mut fused = FusedTerrainMap::new(TerrainParams::default(), FusionParams::default()).unwrap();
/// let floor: Vec<[f32; 3]> = (0..32 * 32)
///     .map(|i| [(i % 32) as f32 * 0.0625 - 1.0, (i / 32) as f32 * 0.0625 + 1.0, 0.0])
///     .collect();
/// for k in 0..3 {
///     // The robot 0.25 m further forward each frame: its points lie 0.25 m nearer.
///     let pts: Vec<[f32; 3]> = floor.iter().map(|p| [p[0], p[1] - 0.25 * k as f32, p[2]]).collect();
///     let map_from_frame = RigidTransform::from_translation([0.0, 0.25 * k as f64, 0.0]);
///     fused.integrate(&pts, HeightVariance::Constant(1e-4), &map_from_frame).unwrap();
/// }
/// assert_eq!(fused.evaluate().class_at(0.0, 2.0), Some(CellClass::Safe));
/// ```
#[derive(Clone, Debug)]
pub struct FusedTerrainMap {
    fusion: FusionParams,
    frame: FrameBins,
    fused: Vec<FusedCell>,
    cells: Vec<CellAccum>,
    /// σ of each cell's fused height, m (NaN without an estimate).
    sigma: Vec<f32>,
    /// Scratch of the per-frame noise scale.
    ratios: Vec<f64>,
    eval: Evaluator,
    frames: usize,
    totals: FusionStats,
}

impl FusedTerrainMap {
    /// An empty map over the grid of `params` (both option sets validated here).
    pub fn new(params: TerrainParams, fusion: FusionParams) -> Result<Self, TerrainError> {
        let geometry = params.geometry()?;
        Self::with_geometry(params, geometry, fusion)
    }

    /// An empty map over an explicit grid (the extent fields of `params` are ignored).
    pub fn with_geometry(
        params: TerrainParams,
        geometry: GridGeometry,
        fusion: FusionParams,
    ) -> Result<Self, TerrainError> {
        fusion.validate()?;
        // the fused map's own uncertainty margin (FusionParams::uncertainty_sigmas)
        let params = TerrainParams {
            uncertainty_sigmas: fusion.uncertainty_sigmas,
            undecided_fraction: fusion.undecided_fraction,
            ..params
        };
        let (params, geometry) = checked_grid(params, geometry)?;
        let n = geometry.len();
        Ok(Self {
            fusion,
            frame: FrameBins::new(n),
            fused: vec![FusedCell::EMPTY; n],
            cells: vec![CellAccum::EMPTY; n],
            sigma: vec![f32::NAN; n],
            ratios: Vec::new(),
            eval: Evaluator::new(params, geometry),
            frames: 0,
            totals: FusionStats::default(),
        })
    }

    /// Folds one frame in: `points` in **this frame's** ground frame (non-finite points
    /// ignored), their height variances, and `map_from_frame` (map = first frame's ground
    /// frame ← this frame's ground frame, e.g. `parallax_geometry::ground_from_ground(&first,
    /// &this)`). `TerrainParams::max_height_m` cuts on the frame's own height.
    /// Errors only when per-point variances do not match the points in number.
    pub fn integrate(
        &mut self,
        points: &[[f32; 3]],
        variance: HeightVariance<'_>,
        map_from_frame: &RigidTransform,
    ) -> Result<FusionStats, TerrainError> {
        let (g, cap) = (self.eval.geometry, self.eval.params.max_height_m);
        let bins = &mut self.frame;
        let points_binned = match variance {
            HeightVariance::Constant(v) => {
                bins.bin(&g, points.iter().map(|&p| (p, v)), map_from_frame, cap)
            }
            HeightVariance::PerPoint(vars) => {
                if vars.len() != points.len() {
                    return Err(TerrainError::VarianceCount {
                        variances: vars.len(),
                        points: points.len(),
                    });
                }
                bins.bin(
                    &g,
                    points.iter().copied().zip(vars.iter().copied()),
                    map_from_frame,
                    cap,
                )
            }
            HeightVariance::Stereo(noise) => bins.bin(
                &g,
                points.iter().map(|&p| (p, noise.height_variance_m2(p))),
                map_from_frame,
                cap,
            ),
        };
        let mut stats = FusionStats {
            points_binned,
            ..FusionStats::default()
        };
        let (floor, gate) = (
            f64::from(self.fusion.min_variance_m2),
            f64::from(self.fusion.gate_sigma),
        );
        let scale = bins.noise_scale_squared(self.eval.params.min_points, &mut self.ratios);
        stats.noise_scale = scale.sqrt();
        for &i in &bins.touched {
            let (Some(cell), Some(fused)) = (bins.cells.get_mut(i), self.fused.get_mut(i)) else {
                continue;
            };
            let m = Measurement::from_accum(&cell.acc, scale * cell.variance_sum_m2, floor);
            *cell = FrameCell::EMPTY;
            match fused.update(&m, gate) {
                Outcome::New => stats.cells_new += 1,
                Outcome::Fused => stats.cells_fused += 1,
                Outcome::Replaced => stats.cells_replaced += 1,
                Outcome::Rejected => stats.cells_rejected += 1,
            }
        }
        bins.touched.clear();
        if let Some(window_m) = self.fusion.window_m {
            let t = map_from_frame.translation_m();
            stats.cells_dropped = self.drop_outside(t[0] as f32, t[1] as f32, window_m);
        }
        self.frames += 1;
        self.totals += stats;
        Ok(stats)
    }

    /// Clears the cells farther than `window_m` from (x, y); returns how many held data.
    fn drop_outside(&mut self, x_m: f32, y_m: f32, window_m: f32) -> usize {
        let g = self.eval.geometry;
        let mut dropped = 0;
        for (i, cell) in self.fused.iter_mut().enumerate() {
            if cell.n == 0 {
                continue;
            }
            let (cx, cy) = g.cell_centre(i % g.cols, i / g.cols);
            if (cx - x_m).hypot(cy - y_m) > window_m {
                *cell = FusedCell::EMPTY;
                dropped += 1;
            }
        }
        dropped
    }

    /// The map of everything fused so far: the single-frame layers and classes
    /// (`points_binned` = points of every frame that fell inside the map).
    pub fn evaluate(&mut self) -> &TerrainMap {
        for ((out, sigma), cell) in self.cells.iter_mut().zip(&mut self.sigma).zip(&self.fused) {
            *out = cell.accum();
            *sigma = cell.variance_m2.sqrt() as f32;
        }
        self.eval.map.points_binned = self.totals.points_binned;
        self.eval
            .evaluate(&self.cells, Some(&self.sigma), None, None)
    }

    /// The map of the last [`evaluate`](Self::evaluate).
    pub fn last_map(&self) -> &TerrainMap {
        &self.eval.map
    }

    /// The fused height variance of cell (col, row), m² (NaN without an estimate).
    pub fn height_variance_m2(&self, col: usize, row: usize) -> f32 {
        let g = &self.eval.geometry;
        self.fused[row * g.cols + col].variance_m2 as f32
    }

    /// The fused height variance, one pixel per cell (NaN without an estimate).
    pub fn height_variance_image(&self) -> FloatImage {
        let g = &self.eval.geometry;
        FloatImage::from_fn(g.cols, g.rows, |c, r| self.height_variance_m2(c, r))
    }

    /// Evaluates, then writes the single-frame files and `variance.pfm` into `dir`;
    /// `map.json` also says how the map was fused (`fusion`: the frames and the
    /// [`FusionParams`], whose margin replaced the map options' `uncertainty_sigmas` and
    /// `undecided_fraction`).
    pub fn write_files(
        &mut self,
        dir: &Path,
        render: &RenderOptions,
    ) -> Result<FusedMapFiles, TerrainError> {
        self.evaluate();
        let patch_cells = 2 * self.eval.radius + 1;
        let f = &self.fusion;
        let fusion = serde_json::json!({
            "frames": self.frames,
            "gate_sigma": tidy(f.gate_sigma),
            "min_variance_m2": tidy(f.min_variance_m2),
            "window_m": f.window_m.map(tidy),
            "uncertainty_sigmas": tidy(f.uncertainty_sigmas),
            "undecided_fraction": tidy(f.undecided_fraction),
        });
        let (map, params) = (&self.eval.map, &self.eval.params);
        let extra = Some(("fusion", fusion));
        let map = write_map_files_with(dir, map, params, patch_cells, render, extra)?;
        let variance_pfm = dir.join("variance.pfm");
        write_pfm(&variance_pfm, &self.height_variance_image())?;
        Ok(FusedMapFiles { map, variance_pfm })
    }

    /// Forgets every frame (the grid and options stay).
    pub fn clear(&mut self) {
        self.fused.fill(FusedCell::EMPTY);
        self.frames = 0;
        self.totals = FusionStats::default();
    }

    /// The map options (their uncertainty margin the fusion's,
    /// [`FusionParams::uncertainty_sigmas`] and [`FusionParams::undecided_fraction`]).
    pub fn params(&self) -> &TerrainParams {
        &self.eval.params
    }

    /// The fusion options.
    pub fn fusion_params(&self) -> &FusionParams {
        &self.fusion
    }

    /// The grid.
    pub fn geometry(&self) -> &GridGeometry {
        &self.eval.geometry
    }

    /// Patch radius in cells (the patch is `2r + 1` cells square).
    pub fn patch_radius_cells(&self) -> usize {
        self.eval.radius
    }

    /// Frames integrated since creation or [`clear`](Self::clear).
    pub fn frames_integrated(&self) -> usize {
        self.frames
    }

    /// [`FusionStats`] summed over those frames.
    pub fn totals(&self) -> FusionStats {
        self.totals
    }
}
