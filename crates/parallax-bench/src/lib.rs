//! `parallax-bench` owns the paper's benchmarking method and what is derived from it:
//! machine information, the 100-best harness over the stereo engine's own stage timings,
//! the result JSON, the fits of α, β (eq. 5) and the scaling exponent (eq. 8), the Table 2
//! layout, and the `[compute]` profile read by `parallax design --profile`.
//!
//! It never times a stage itself: the engine's instrumentation does (ms and CPU cycles). It
//! reads the TSC only to report its rate (`MachineInfo::tsc_mhz`).

pub mod clock;
mod error;
mod fit;
mod harness;
mod machine;
mod profile;
mod result;
mod size;
pub mod stats;
pub mod table2;

pub use error::BenchError;
pub use fit::{
    check_consistent, choose_reference, common_algorithm, density_by_size, distinct_clocks_ns,
    fit_all, fit_clock, fit_clock_beta_zero, fit_scaling, fitted_stages, terrain_factor,
    AlphaBetaMode, ClockedReport, DensityFit, FitInput, FitReport, ScalingFit, StageFit,
    TerrainFactor, EQ8_TOLERANCE, PAPER_REFERENCE_SIZE,
};
pub use harness::{summarize, Harness, StageSample};
pub use machine::{cpuinfo_field, MachineInfo};
pub use profile::ComputeProfile;
pub use result::{
    density_line, BenchReport, DensityResult, StageResult, STAGE_DISPARITY, STAGE_POINT_CLOUD,
    STAGE_RECTIFY, STAGE_STEREO, STAGE_TERRAIN, STAGE_TOTAL, STEREO_STAGES,
};
pub use size::{ImageSize, SizeSpec};
pub use stats::{least_squares, median, LineFit};
