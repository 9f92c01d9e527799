//! `parallax-terrain` owns the Stereo Mapper (paper Section 7.2): ground-frame points →
//! a 2.5-D grid map with named float layers (count, min/max/mean height, variance,
//! slope, roughness, step, goodness) and a class per cell (safe, somewhat safe, unsafe,
//! unknown), plus its renderings (top-down PNG, overlay) and files (PFM, `map.json`).
//!
//! Independent of the stereo engine: the input is `&[[f32; 3]]` in the ground frame
//! (x right, y forward, z up, origin on the ground below the left camera; see
//! `parallax_geometry::GroundFromCamera` for the camera → ground convention). Fast by construction: one
//! binning pass into flat arrays, patch moments from summed-area tables and the step from
//! van Herk / Gil-Werman sliding max/min, so no per-cell cost grows with the patch.
//!
//! Over a drive, [`FusedTerrainMap`] fuses frames into one map in the first frame's ground
//! frame (per-cell Kalman height and variance, outlier gate, optional window), evaluated
//! by the same code into the same layers and files; [`StereoHeightNoise`] gives each
//! point's height variance from the stereo error model.

mod binning;
mod error;
mod evaluate;
mod fusion;
mod fusion_grid;
mod fusion_params;
mod geometry;
mod goodness;
mod ground_fit;
mod integral;
mod map;
mod mapper;
mod margins;
mod output;
mod params;
mod ray_slope;
mod reference;
mod render;
mod sliding;
mod uncertainty;

pub use error::TerrainError;
pub use fusion::{FusedMapFiles, FusedTerrainMap};
pub use fusion_params::{
    FusionParams, FusionStats, DEFAULT_FUSED_UNCERTAINTY_SIGMAS, DEFAULT_FUSED_UNDECIDED_FRACTION,
    DEFAULT_GATE_SIGMA, DEFAULT_MIN_VARIANCE_M2,
};
pub use geometry::{GridGeometry, MAX_CELLS};
pub use goodness::{
    goodness, goodness_with_margins, hazard, Margins, PlaneFit, MIN_PLANE_POINTS, PLANE_DEGENERACY,
};
pub use ground_fit::{fit_ground_plane, GroundFitParams, MIN_GROUND_POINTS};
pub use map::{CellClass, ClassCounts, Layer, TerrainMap};
pub use mapper::TerrainMapper;
pub use output::{map_json, write_map_files, MapFiles};
pub use params::*;
pub use render::{
    overlay_classes, render_map_picture, render_top_down, with_class_legend, RenderOptions,
    DEFAULT_PX_PER_CELL, MAX_RENDER_PIXELS, SAFE_RGB, SOMEWHAT_SAFE_RGB, UNKNOWN_RGB, UNSAFE_RGB,
};
pub use uncertainty::{
    HeightVariance, StereoErrorModel, StereoHeightNoise, DEFAULT_DISPARITY_SIGMA_PX,
};
