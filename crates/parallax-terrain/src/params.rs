//! Terrain-map options: the grid extent and the robot's limits ([`TerrainParams`]).

use crate::{GridGeometry, TerrainError};

/// Default cell side (paper Section 7.2 used 12.5 cm and 25 cm).
pub const DEFAULT_CELL_M: f32 = 0.125;
/// Default map width across (x from −W/2 to +W/2).
pub const DEFAULT_WIDTH_M: f32 = 8.0;
/// Default map depth forward (y from 0 to DEPTH).
pub const DEFAULT_DEPTH_M: f32 = 10.0;
/// Default minimum number of points for a cell to be known.
pub const DEFAULT_MIN_POINTS: u32 = 3;
/// Default side of the robot-sized patch the plane is fitted over.
pub const DEFAULT_PATCH_M: f32 = 0.5;
/// Default critical slope of the plane normal.
pub const DEFAULT_MAX_SLOPE_DEG: f32 = 20.0;
/// Default critical step, the smallest obstacle height h_obs (Hyperion: 0.2 m).
pub const DEFAULT_MAX_STEP_M: f32 = 0.2;
/// Default critical roughness (RMS residual of the plane fit).
pub const DEFAULT_MAX_ROUGHNESS_M: f32 = 0.08;
/// Default: goodness ≥ this is safe.
pub const DEFAULT_SAFE_ABOVE: f32 = 0.5;
/// Default: goodness < this is unsafe.
pub const DEFAULT_UNSAFE_BELOW: f32 = 0.2;
// The single-frame defaults below (k, undecided fraction, k_pos, the cell scatter, the
// sparse-cell fraction and the noise-scaled edge smear) were chosen together on rendered
// rock fields at σ 1.5, 6 and 12 grey levels (terrain README, *Robust defaults*, round 7;
// the earlier defaults were k 2, undecided 0.75 and every other option off); the spread
// cap was added in round 8.

/// Default k of the uncertainty margin: each statistic enters its hazard as
/// `value − k·σ` (σ its own standard deviation from the cells' height variance).
pub const DEFAULT_UNCERTAINTY_SIGMAS: f32 = 1.25;
/// Default: a statistic whose margin k·σ is at least this fraction of its critical
/// value, and which could be unsafe within that margin, leaves its cell unknown.
pub const DEFAULT_UNDECIDED_FRACTION: f32 = 0.4;
/// Default k_pos of the position margin (0 is off): see [`TerrainParams::position_sigmas`].
pub const DEFAULT_POSITION_SIGMAS: f32 = 1.0;
/// Default of [`TerrainParams::min_count_fraction`] (0 is off).
pub const DEFAULT_MIN_COUNT_FRACTION: f32 = 0.25;
/// Default of [`TerrainParams::edge_smear_px`] (0 is off): SGM's census half-height.
pub const DEFAULT_EDGE_SMEAR_PX: f32 = 3.0;
/// Default of [`TerrainParams::spread_cap`] (0 is off): round 8's pick.
pub const DEFAULT_SPREAD_CAP: f32 = 1.5;

/// Which per-cell heights the step (largest height difference in the patch) is taken over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepFrom {
    /// Highest point minus lowest point of the patch's known cells (the literal
    /// definition; sees obstacles smaller than a cell, but also every outlier point).
    PointExtremes,
    /// Highest minus lowest cell **mean** height of the patch: robust to point noise,
    /// blind to obstacles much narrower than a cell (the default: see the README's
    /// *Robust defaults* for the measurements).
    #[default]
    CellMeans,
    /// The larger of (highest cell mean − the patch's median cell mean) and (median −
    /// lowest cell mean): the reference is the patch's ground, robust to a rock covering
    /// less than half the patch and far less noisy than one cell (σ_ref ≈ 1.25·σ/√n over
    /// n cells), so pure noise gives about 2σ where max − min gives about 4σ. Counts
    /// only one side of a slope (the slope hazard sees slopes).
    MedianReference,
}

/// What the patch plane (slope and roughness) is fitted to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaneFrom {
    /// Every point of the patch (the classic definition): the roughness is the points'
    /// RMS residual, so it counts each cell's own height scatter, point noise and a
    /// cell's mix of two surfaces (a rock's edge pixels placed on the ground in front of
    /// it) as much as the relief between cells (the default).
    #[default]
    Points,
    /// One sample per known cell, its mean height at its centre, equally weighted (each
    /// cell mean is one measurement with the same correlated sensor σ): the roughness is
    /// the RMS residual of the cell means about the patch plane, as the step is taken over
    /// cell means, and the slope's margin comes from the fit's own design (the number and
    /// spread of the known cells, σ_g² = σ²·tr(C⁻¹)/(2N)) instead of a full patch's.
    CellMeans,
}

/// Options of the Stereo Mapper. Lengths in metres, angles in degrees.
///
/// The options added after the first release read as *off* when a file lacks them
/// (`#[serde(default)]`): that is how the maps of older files were made, whatever the
/// defaults are now.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerrainParams {
    /// Cell side.
    pub cell_m: f32,
    /// Map width across; the map spans x ∈ [−width_m/2, +width_m/2].
    pub width_m: f32,
    /// Map depth forward; the map spans y ∈ [0, depth_m].
    pub depth_m: f32,
    /// A cell with fewer points is unknown (and takes no part in its neighbours' patches).
    pub min_points: u32,
    /// Side of the robot-sized patch used for the plane fit and the step.
    pub patch_m: f32,
    /// Critical slope: the slope hazard is `slope / max_slope_deg`.
    pub max_slope_deg: f32,
    /// Critical step (h_obs): the step hazard is `step / max_step_m`.
    pub max_step_m: f32,
    /// Heights the step is measured over.
    pub step_from: StepFrom,
    /// Critical roughness: the roughness hazard is `roughness / max_roughness_m`.
    pub max_roughness_m: f32,
    /// Points higher than this above the ground are ignored (overhangs, branches, a
    /// roof the robot passes under); `f32::INFINITY` keeps every point.
    pub max_height_m: f32,
    /// Goodness ≥ `safe_above` is safe.
    pub safe_above: f32,
    /// Goodness < `unsafe_below` is unsafe; between the two is somewhat safe.
    pub unsafe_below: f32,
    /// k: each statistic's hazard is taken at `value − k·σ` (0 ignores the uncertainty).
    pub uncertainty_sigmas: f32,
    /// A statistic with `k·σ ≥ undecided_fraction · critical` that could be unsafe
    /// within its margin makes an otherwise not-unsafe cell unknown.
    pub undecided_fraction: f32,
    /// Single frame, stereo error model: widen each cell's σ by the height error its
    /// range error makes where the ground slopes along the ray (see
    /// [`TerrainMapper::map_with_variance`](crate::TerrainMapper::map_with_variance)).
    /// Off by default: with k 1.25 and undecided fraction 0.4 it beat the defaults on 18
    /// rendered fields but not on 5 held-out ones (terrain README, *Robust defaults*).
    #[serde(default)]
    pub slope_range_error: bool,
    /// Single frame, stereo error model: k_pos of the **position** margin. A disparity
    /// error moves a point along its ray, by σ_pos = σ_h·d/(H − z) horizontally (d its
    /// distance from the camera's foot, H the camera height), so a cell's content may
    /// belong up to k_pos·σ_pos away along the ray (a rock's surface seen in the ground
    /// cell in front of it). An unsafe cell stays unsafe only if it is also unsafe over
    /// its patch shrunk by k_pos·σ_pos along the ray (rounded to cells, per axis);
    /// otherwise it is unknown. Default 1; 0 is off (see
    /// [`TerrainMapper::map_with_variance`](crate::TerrainMapper::map_with_variance)).
    #[serde(default)]
    pub position_sigmas: f32,
    /// With per-point variances: add each cell's own scatter over its count
    /// (spread/n, the standard error of independent errors such as a few mismatched
    /// points) to its σ², on top of the sensor part (taken as correlated within the cell).
    /// On by default.
    #[serde(default)]
    pub cell_scatter: bool,
    /// Single frame, stereo error model: a cell holding fewer points than this fraction
    /// of what the camera sees of level ground there (f²·(H − z̄)/Z³ pixels per m², Z
    /// the depth of the cell centre at its mean height z̄, H the camera height) is
    /// **unknown** and takes no part in its neighbours' patches. Such a cell lies mostly
    /// in a rock's occlusion shadow: its own surface is hidden and the few points it
    /// holds are strays of a depth edge (rock pixels given the background's disparity,
    /// or background pixels the rock's), 0.2-1 m from their true place (terrain README,
    /// *Robust defaults*, round 5). Default 0.25; 0 is off.
    #[serde(default)]
    pub min_count_fraction: f32,
    /// Single frame, stereo error model: the **edge smear** of the matcher, in image
    /// rows. A window (or smoothness-regularised) matcher spreads a nearer surface's
    /// disparity over up to this many rows past its silhouette, which puts a rock's
    /// surface on the ground up to E·ρ²/(f·(H − z̄)) m nearer than it is (ρ the slant
    /// range, f the focal length px; [`StereoHeightNoise::ground_length_of_rows_m`](crate::StereoHeightNoise::ground_length_of_rows_m)).
    /// An unsafe cell stays unsafe only if it is also unsafe over its patch with the
    /// **far** side (away from the camera) shrunk by that length (rounded to cells, per
    /// axis), on top of the position margin's symmetric shrink; otherwise it is unknown
    /// (terrain README, *Robust defaults*, round 6). Default 3 (SGM's census half-height,
    /// scaled by [`Self::edge_smear_scaled`]); 0 is off.
    #[serde(default)]
    pub edge_smear_px: f32,
    /// With [`Self::edge_smear_px`] E > 0: the smear is E·s rows, s the frame's measured
    /// **noise scale** ([`TerrainMapper::noise_scale`](crate::TerrainMapper::noise_scale),
    /// ≥ 1: how much more the cells scatter than the stereo model's σ_d predicts). A
    /// noisier image gives the matcher's data term less contrast against its smoothness
    /// term, so a nearer surface's disparity spreads farther past its silhouette: at σ 12
    /// grey levels (s ≈ 3) the two-surface cells lie a cell or more in front of a rock
    /// even at 2-4 m, where E rows alone round to no shrink (terrain README, *Robust
    /// defaults*, round 7). On by default; off: E rows whatever the noise.
    #[serde(default)]
    pub edge_smear_scaled: bool,
    /// What the patch plane (slope, roughness) is fitted to (see [`PlaneFrom`]).
    #[serde(default)]
    pub plane_from: PlaneFrom,
    /// Single frame, stereo error model: the **spread cap** c of the plane fit. The
    /// roughness is the points' RMS residual about the patch plane, so a cell's own
    /// spread of heights counts in it. A cell can hold two surfaces only as far apart as
    /// the levels around it, and the largest spread of a mix of two levels R apart is
    /// R/2. A cell whose points scatter more than one surface does (variance above 2²
    /// times the model's point variance, scaled by the frame's noise scale) and whose mean
    /// lies **below every single-surface cell** of its 3 × 3 neighbourhood holds strays
    /// from under the surface around it (the top of a rock whose pixels the matcher gave
    /// the background's disparity, placed farther and lower; terrain README, *Robust
    /// defaults*, round 8): with c > 0 its points' deviations from its mean are shrunk
    /// before the plane fit so that its variance is at most the scaled model's +
    /// (c·R/2)², R from its mean to the highest of those neighbours. A ground cell
    /// holding a nearer rock's pixels lies above the clean ground beside it and is never
    /// capped. Cell means (the step) are unchanged. Default 1.5; 0 is off.
    #[serde(default)]
    pub spread_cap: f32,
}

impl Default for TerrainParams {
    fn default() -> Self {
        Self {
            cell_m: DEFAULT_CELL_M,
            width_m: DEFAULT_WIDTH_M,
            depth_m: DEFAULT_DEPTH_M,
            min_points: DEFAULT_MIN_POINTS,
            patch_m: DEFAULT_PATCH_M,
            max_slope_deg: DEFAULT_MAX_SLOPE_DEG,
            max_step_m: DEFAULT_MAX_STEP_M,
            step_from: StepFrom::CellMeans,
            max_roughness_m: DEFAULT_MAX_ROUGHNESS_M,
            max_height_m: f32::INFINITY,
            safe_above: DEFAULT_SAFE_ABOVE,
            unsafe_below: DEFAULT_UNSAFE_BELOW,
            uncertainty_sigmas: DEFAULT_UNCERTAINTY_SIGMAS,
            undecided_fraction: DEFAULT_UNDECIDED_FRACTION,
            slope_range_error: false,
            position_sigmas: DEFAULT_POSITION_SIGMAS,
            cell_scatter: true,
            min_count_fraction: DEFAULT_MIN_COUNT_FRACTION,
            plane_from: PlaneFrom::Points,
            edge_smear_px: DEFAULT_EDGE_SMEAR_PX,
            edge_smear_scaled: true,
            spread_cap: DEFAULT_SPREAD_CAP,
        }
    }
}

fn positive(name: &'static str, value: f32) -> Result<(), TerrainError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TerrainError::InvalidParam {
            name,
            value: f64::from(value),
            expected: "a finite value > 0",
        })
    }
}

impl TerrainParams {
    /// Checks every option; the mapper calls this.
    pub fn validate(&self) -> Result<(), TerrainError> {
        positive("cell_m", self.cell_m)?;
        positive("width_m", self.width_m)?;
        positive("depth_m", self.depth_m)?;
        positive("patch_m", self.patch_m)?;
        positive("max_slope_deg", self.max_slope_deg)?;
        positive("max_step_m", self.max_step_m)?;
        positive("max_roughness_m", self.max_roughness_m)?;
        // a robot-sized patch larger than the map would fit one plane to everything
        if self.patch_m > self.width_m.min(self.depth_m) {
            return Err(TerrainError::InvalidParam {
                name: "patch_m",
                value: f64::from(self.patch_m),
                expected: "at most the map's width and depth (width_m, depth_m)",
            });
        }
        if self.patch_m < self.cell_m {
            return Err(TerrainError::InvalidParam {
                name: "patch_m",
                value: f64::from(self.patch_m),
                expected: "at least one cell (cell_m)",
            });
        }
        if self.max_slope_deg >= 90.0 {
            return Err(TerrainError::InvalidParam {
                name: "max_slope_deg",
                value: f64::from(self.max_slope_deg),
                expected: "an angle below 90 degrees",
            });
        }
        if self.max_height_m.is_nan() || self.max_height_m <= 0.0 {
            return Err(TerrainError::InvalidParam {
                name: "max_height_m",
                value: f64::from(self.max_height_m),
                expected: "a height above the ground > 0 m (inf: keep every point)",
            });
        }
        if !(self.uncertainty_sigmas.is_finite() && self.uncertainty_sigmas >= 0.0) {
            return Err(TerrainError::InvalidParam {
                name: "uncertainty_sigmas",
                value: f64::from(self.uncertainty_sigmas),
                expected: "a finite k >= 0 (0: ignore the uncertainty)",
            });
        }
        positive("undecided_fraction", self.undecided_fraction)?;
        if !(self.position_sigmas.is_finite() && self.position_sigmas >= 0.0) {
            return Err(TerrainError::InvalidParam {
                name: "position_sigmas",
                value: f64::from(self.position_sigmas),
                expected: "a finite k >= 0 (0: no position margin)",
            });
        }
        if !(self.edge_smear_px.is_finite() && self.edge_smear_px >= 0.0) {
            return Err(TerrainError::InvalidParam {
                name: "edge_smear_px",
                value: f64::from(self.edge_smear_px),
                expected: "a finite number of image rows >= 0 (0: off)",
            });
        }
        if !(self.spread_cap.is_finite() && self.spread_cap >= 0.0) {
            return Err(TerrainError::InvalidParam {
                name: "spread_cap",
                value: f64::from(self.spread_cap),
                expected: "a finite factor >= 0 of half the neighbourhood's relief (0: off)",
            });
        }
        if !(self.min_count_fraction.is_finite() && (0.0..=1.0).contains(&self.min_count_fraction))
        {
            return Err(TerrainError::InvalidParam {
                name: "min_count_fraction",
                value: f64::from(self.min_count_fraction),
                expected: "a fraction in [0, 1] (0: off)",
            });
        }
        if self.min_points == 0 {
            return Err(TerrainError::InvalidParam {
                name: "min_points",
                value: 0.0,
                expected: "at least 1",
            });
        }
        let unit = |v: f32| v.is_finite() && (0.0..=1.0).contains(&v);
        if !unit(self.unsafe_below) {
            return Err(TerrainError::InvalidParam {
                name: "unsafe_below",
                value: f64::from(self.unsafe_below),
                expected: "a goodness in [0, 1]",
            });
        }
        if !unit(self.safe_above) || self.safe_above < self.unsafe_below {
            return Err(TerrainError::InvalidParam {
                name: "safe_above",
                value: f64::from(self.safe_above),
                expected: "a goodness in [unsafe_below, 1]",
            });
        }
        Ok(())
    }

    /// The grid these options describe: `round(width/cell)` × `round(depth/cell)` cells,
    /// centred across x, starting at y = 0.
    pub fn geometry(&self) -> Result<GridGeometry, TerrainError> {
        self.validate()?;
        GridGeometry::from_extent(self.cell_m, self.width_m, self.depth_m)
    }

    /// Patch radius in cells: the patch is `2r + 1` cells square, the odd count nearest
    /// to `patch_m / cell_m` (0.5 m at 12.5 cm → 5 cells; at 25 cm → 3 cells).
    pub fn patch_radius_cells(&self) -> usize {
        let side = f64::from(self.patch_m) / f64::from(self.cell_m);
        let r = ((side - 1.0) / 2.0).round();
        if r.is_finite() && r > 0.0 {
            r as usize
        } else {
            0
        }
    }
}
