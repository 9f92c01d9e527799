//! The Stereo Mapper's flags (grid, hazards, classes, picture): `parallax terrain`'s map
//! options, mapped onto `parallax_terrain::TerrainParams` and `RenderOptions`.

use anyhow::bail;
use parallax_terrain::{
    FusionParams, PlaneFrom, RenderOptions, StepFrom, TerrainError, TerrainMapper, TerrainParams,
};

/// Grid, hazard and class options of the terrain map.
#[derive(clap::Args, Clone, Debug)]
pub struct TerrainMapArgs {
    /// Cell side, metres (the paper used 0.125 and 0.25).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_CELL_M)]
    pub cell_m: f32,
    /// Map extent WIDTHxDEPTH in metres: x from −W/2 to +W/2, y from 0 to DEPTH.
    #[arg(long, default_value = "8x10", value_parser = parse_extent)]
    pub extent_m: (f32, f32),
    /// A cell with fewer points is unknown.
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MIN_POINTS)]
    pub min_points: u32,
    /// Side of the robot-sized patch for the plane fit and the step, metres (rounded to
    /// an odd number of cells).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_PATCH_M)]
    pub patch_m: f32,
    /// Critical slope of the patch plane, degrees (slope hazard 1 there).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MAX_SLOPE_DEG)]
    pub max_slope_deg: f32,
    /// Critical step h_obs, metres: the largest height difference in the patch.
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MAX_STEP_M)]
    pub max_step_m: f32,
    /// Heights the step is measured over: `means` (highest − lowest cell mean; robust to
    /// noisy points, the default), `extremes` (highest − lowest point of the patch;
    /// sees obstacles narrower than a cell, but turns point noise into obstacles) or
    /// `median` (from the patch's median cell mean to its highest or lowest: less noise,
    /// but a rock wider than half the patch lifts the median).
    #[arg(long, value_enum, default_value_t = StepFromArg::Means)]
    pub step_from: StepFromArg,
    /// Critical roughness (RMS residual of the patch plane), metres.
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MAX_ROUGHNESS_M)]
    pub max_roughness_m: f32,
    /// Ignore points higher than this above the ground, metres (overhangs the robot
    /// passes under; default: keep all).
    #[arg(long)]
    pub max_height_m: Option<f32>,
    /// Goodness at or above this is safe (green).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_SAFE_ABOVE)]
    pub safe_above: f32,
    /// Goodness below this is unsafe (red); in between is somewhat safe (yellow).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_UNSAFE_BELOW)]
    pub unsafe_below: f32,
    /// Uncertainty margin k: a statistic counts at its value less k of its own σ, from the
    /// cells' height variance (stereo error model, σ_Z = Z²·σ_d/(f·b) along each ray,
    /// scaled up when a frame scatters more than the model): the step with each extreme
    /// cell's own σ, the slope with the patch's gradient error, the roughness in
    /// quadrature. 0 ignores the uncertainty. [default: 1.25 for a single frame, chosen
    /// with the position margin, sparse cells and edge smear; 2 for a fused map
    /// (--sequence, or a run's fused map), which applies none of those]
    #[arg(long)]
    pub uncertainty_sigmas: Option<f32>,
    /// A cell is unknown (too uncertain to decide) when a statistic could be unsafe
    /// within its margin k·σ and that margin is at least this fraction of its critical
    /// value. [default: 0.4 for a single frame, 0.75 for a fused map]
    #[arg(long)]
    pub undecided_fraction: Option<f32>,
    /// Widen each cell's σ by the height error its range error makes where the ground
    /// slopes along the ray (a disparity error moves points along their rays, mostly
    /// horizontally at range, so a rock's flank shifted towards the camera raises the
    /// cells in front of it). Stereo input only; off keeps the vertical error alone (the
    /// default: see the terrain README, *Robust defaults*, for where it helps; it pairs
    /// with --uncertainty-sigmas 1.25 --undecided-fraction 0.4).
    #[arg(long)]
    pub slope_range_error: bool,
    /// Position margin k_pos: a disparity error moves a point along its ray, by
    /// σ_h·d/(H − z) horizontally, so a rock's surface can show in the ground cell in
    /// front of it. An unsafe cell stays unsafe only if it is also unsafe over its patch
    /// shrunk by k_pos of that σ along the ray; otherwise it is unknown. Stereo input
    /// only; 0 is off (default 1).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_POSITION_SIGMAS)]
    pub position_sigmas: f32,
    /// Add each cell's own scatter over its point count (the standard error of
    /// independent errors, such as a few mismatched points in a sparse cell) to its σ².
    /// Stereo input only; on by default (`--cell-scatter false` turns it off).
    #[arg(
        long,
        num_args = 0..=1,
        default_value_t = TerrainParams::default().cell_scatter,
        default_missing_value = "true",
        action = clap::ArgAction::Set
    )]
    pub cell_scatter: bool,
    /// A cell holding fewer points than this fraction of what the camera sees of level
    /// ground there (f²·(H − z)/Z³ pixels per m²) is unknown: mostly occluded, its few
    /// points strays of a depth edge. Stereo input only; 0 is off (default 0.25).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MIN_COUNT_FRACTION)]
    pub min_count_fraction: f32,
    /// Edge smear of the matcher, image rows: a nearer surface's disparity spreads over up
    /// to this many rows past its silhouette, putting a rock's surface on the ground in
    /// front of it (rows·ρ²/(f·(H − z)) m nearer). An unsafe cell stays unsafe only if it
    /// is also unsafe over its patch with the far side shrunk by that length; otherwise
    /// it is unknown. Stereo input only; 0 is off (default 3, SGM's census half-height,
    /// times the frame's noise scale: see --edge-smear-scaled).
    #[arg(long, default_value_t = TerrainParams::default().edge_smear_px)]
    pub edge_smear_px: f32,
    /// Scale --edge-smear-px by the frame's measured noise scale s (≥ 1, how much more
    /// the cells scatter than the stereo model predicts): a noisier image lets the
    /// matcher spread a nearer surface's disparity farther. On by default;
    /// `--edge-smear-scaled false` keeps the given rows whatever the noise.
    #[arg(
        long,
        num_args = 0..=1,
        default_value_t = TerrainParams::default().edge_smear_scaled,
        default_missing_value = "true",
        action = clap::ArgAction::Set
    )]
    pub edge_smear_scaled: bool,
    /// Spread cap of the plane fit, c: a cell whose points scatter more than one surface
    /// does and whose mean lies below every single-surface cell of its 3 × 3
    /// neighbourhood (a raised top holding strays from under it) has its height
    /// deviations shrunk about its mean to at most the noise model's + (c·R/2)² in
    /// variance before the slope and roughness fit, R from its mean to the highest of
    /// those neighbours. Cell means (the step) are unchanged. Stereo input only; 0 is off.
    #[arg(long, default_value_t = TerrainParams::default().spread_cap)]
    pub spread_cap: f32,
    /// What the patch plane (slope and roughness) is fitted to: `points` (every point:
    /// the roughness counts each cell's own scatter, e.g. a rock's edge pixels placed on
    /// the ground in front of it; the default) or `means` (one sample per known cell,
    /// its mean height, as the step; the slope's margin from the known cells' number
    /// and spread).
    #[arg(long, value_enum, default_value_t = PlaneFromArg::Points)]
    pub plane_from: PlaneFromArg,
    /// σ_d of the stereo error model, px: the matcher's sub-pixel disparity noise
    /// [default: 0.21, SGM's, measured on rendered rock fields; see the README]. Stereo
    /// input only: a PLY cloud carries no calibration, and a given --disparity map (e.g.
    /// ground truth) is not the matcher's, so their maps ignore uncertainty unless this
    /// is given.
    #[arg(long)]
    pub disparity_sigma_px: Option<f64>,
    /// Pixels per cell side in map.png.
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_PX_PER_CELL)]
    pub px_per_cell: usize,
}

/// `--step-from` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepFromArg {
    /// Highest minus lowest point in the patch.
    Extremes,
    /// Highest minus lowest cell mean height in the patch.
    Means,
    /// From the patch's median cell mean to its highest or lowest cell mean.
    Median,
}

/// `--plane-from` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlaneFromArg {
    /// Every point of the patch.
    Points,
    /// One sample per known cell: its mean height at its centre.
    Means,
}

/// Parses `WIDTHxDEPTH` (metres), e.g. `8x10`.
fn parse_extent(s: &str) -> Result<(f32, f32), String> {
    let (w, d) = parallax_image::split_pair_x(s)
        .ok_or_else(|| format!("`{s}`: expected WIDTHxDEPTH in metres, e.g. 8x10"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("`{s}`: `{t}` is not a positive length in metres"))
    };
    Ok((num(w)?, num(d)?))
}

impl TerrainMapArgs {
    /// The mapper's parameters (validated by `TerrainMapper::new`).
    pub fn params(&self) -> TerrainParams {
        TerrainParams {
            cell_m: self.cell_m,
            width_m: self.extent_m.0,
            depth_m: self.extent_m.1,
            min_points: self.min_points,
            patch_m: self.patch_m,
            max_slope_deg: self.max_slope_deg,
            max_step_m: self.max_step_m,
            step_from: match self.step_from {
                StepFromArg::Extremes => StepFrom::PointExtremes,
                StepFromArg::Means => StepFrom::CellMeans,
                StepFromArg::Median => StepFrom::MedianReference,
            },
            max_roughness_m: self.max_roughness_m,
            max_height_m: self.max_height_m.unwrap_or(f32::INFINITY),
            safe_above: self.safe_above,
            unsafe_below: self.unsafe_below,
            uncertainty_sigmas: self
                .uncertainty_sigmas
                .unwrap_or(parallax_terrain::DEFAULT_UNCERTAINTY_SIGMAS),
            undecided_fraction: self
                .undecided_fraction
                .unwrap_or(parallax_terrain::DEFAULT_UNDECIDED_FRACTION),
            slope_range_error: self.slope_range_error,
            position_sigmas: self.position_sigmas,
            cell_scatter: self.cell_scatter,
            min_count_fraction: self.min_count_fraction,
            plane_from: match self.plane_from {
                PlaneFromArg::Points => PlaneFrom::Points,
                PlaneFromArg::Means => PlaneFrom::CellMeans,
            },
            edge_smear_px: self.edge_smear_px,
            edge_smear_scaled: self.edge_smear_scaled,
            spread_cap: self.spread_cap,
        }
    }

    /// The fused map's options: the library's, with --uncertainty-sigmas and
    /// --undecided-fraction when given (else the fused map's own defaults, k 2 and 0.75).
    pub fn fusion_params(&self) -> FusionParams {
        let d = FusionParams::default();
        FusionParams {
            uncertainty_sigmas: self.uncertainty_sigmas.unwrap_or(d.uncertainty_sigmas),
            undecided_fraction: self.undecided_fraction.unwrap_or(d.undecided_fraction),
            ..d
        }
    }

    /// The mapper for these options; a refused option is named by its flag.
    pub fn mapper(&self) -> anyhow::Result<TerrainMapper> {
        TerrainMapper::new(self.params()).map_err(|e| {
            let flag = match &e {
                TerrainError::InvalidParam { name, .. } => flag_of(name),
                _ => "--cell-m/--extent-m",
            };
            anyhow::Error::new(e).context(format!("bad terrain options ({flag})"))
        })
    }

    /// σ_d for maps matched by Parallax (`--disparity-sigma-px` or the measured default).
    pub fn matcher_sigma_px(&self) -> f64 {
        self.disparity_sigma_px
            .unwrap_or(parallax_terrain::DEFAULT_DISPARITY_SIGMA_PX)
    }

    /// The picture's options (`--px-per-cell` in 1..=64).
    pub fn render_options(&self) -> anyhow::Result<RenderOptions> {
        if self.px_per_cell == 0 || self.px_per_cell > 64 {
            bail!("--px-per-cell {}: expected 1..=64", self.px_per_cell);
        }
        Ok(RenderOptions {
            px_per_cell: self.px_per_cell,
            ..RenderOptions::default()
        })
    }
}

/// The flag of a `TerrainParams` field (the library names fields).
fn flag_of(field: &str) -> &'static str {
    match field {
        "cell_m" => "--cell-m",
        "width_m" | "depth_m" => "--extent-m",
        "min_points" => "--min-points",
        "patch_m" => "--patch-m",
        "max_slope_deg" => "--max-slope-deg",
        "max_step_m" => "--max-step-m",
        "max_roughness_m" => "--max-roughness-m",
        "max_height_m" => "--max-height-m",
        "safe_above" => "--safe-above",
        "unsafe_below" => "--unsafe-below",
        "uncertainty_sigmas" => "--uncertainty-sigmas",
        "undecided_fraction" => "--undecided-fraction",
        "position_sigmas" => "--position-sigmas",
        "min_count_fraction" => "--min-count-fraction",
        "edge_smear_px" => "--edge-smear-px",
        "spread_cap" => "--spread-cap",
        "disparity_sigma_px" => "--disparity-sigma-px",
        _ => "terrain options",
    }
}
