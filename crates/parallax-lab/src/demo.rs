//! The demo's measured design: this machine's stage timings turned into Hyperion's
//! `[compute]` coefficients through `parallax-bench`'s fits (one clock speed: β = 0, α
//! carries it all; `parallax fit` with two clocks separates them), and the design report
//! that follows from them.

use std::path::PathBuf;

use parallax_bench::{fit_all, AlphaBetaMode, BenchReport, ClockedReport, ImageSize, STAGE_STEREO};
use parallax_design::{evaluate, DesignReport, Robot, RobotLoader};

use crate::LabError;

/// Clock assumed when the machine does not report one, MHz.
pub const UNKNOWN_CLOCK_MHZ: f64 = 1000.0;

/// The measured coefficients and the design they give.
pub struct MeasuredDesign {
    pub clock_mhz: f64,
    pub alpha_ms_per_ns: f64,
    /// (stereo + terrain) / stereo at the measured size.
    pub terrain_factor: f64,
    pub robot: Robot,
    pub report: DesignReport,
}

/// Hyperion with α (β = 0), the clock, the reference width and the terrain factor measured
/// in `bench` at `size`.
pub fn measured_hyperion(bench: &BenchReport, size: ImageSize) -> Result<MeasuredDesign, LabError> {
    let clock_mhz = bench.machine.clock_mhz.unwrap_or(UNKNOWN_CLOCK_MHZ);
    let input = ClockedReport::new(PathBuf::from("demo"), bench.clone(), Some(clock_mhz))?;
    let inputs = [input];
    let fit = fit_all(&inputs, AlphaBetaMode::AssumeBetaZero, Some(size))?;
    let alpha_ms_per_ns = fit
        .fits
        .iter()
        .find(|f| f.stage == STAGE_STEREO && ImageSize::new(f.columns, f.rows) == size)
        .map(|f| f.alpha_ms_per_ns)
        .ok_or_else(|| LabError::Input {
            what: format!("no stereo timing at {size} to fit"),
        })?;
    let terrain_factor = fit.terrain_factor.as_ref().map_or(1.0, |t| t.factor);
    let mut robot = RobotLoader::from_preset("hyperion")?.build()?;
    robot.compute.clock_mhz = clock_mhz;
    robot.compute.alpha_ms_per_ns = alpha_ms_per_ns;
    robot.compute.beta_ms = 0.0;
    robot.compute.reference_columns = u32::try_from(size.width).unwrap_or(u32::MAX);
    robot.compute.terrain_factor = terrain_factor;
    let robot = RobotLoader::from_robot(&robot, "Hyperion with measured coefficients")?.build()?;
    let report = evaluate(&robot);
    Ok(MeasuredDesign {
        clock_mhz,
        alpha_ms_per_ns,
        terrain_factor,
        robot,
        report,
    })
}
