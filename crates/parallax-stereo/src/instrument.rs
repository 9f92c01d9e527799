//! Stage instrumentation (the paper's instrumented `StereoEngine` base class): wall time
//! from the monotonic clock and, on x86_64, CPU time-stamp-counter cycles.
//! [`Instrument::time`] times any closure, so callers (benchmarks, a terrain stage) add
//! stages without touching engine code.

use std::time::Instant;

/// Stage names of the engine (the paper's `preProcessImages`, `generateDisparity`,
/// `generatePtCloud`).
pub const STAGE_RECTIFY: &str = "rectify";
pub const STAGE_DISPARITY: &str = "disparity";
pub const STAGE_POINT_CLOUD: &str = "point_cloud";

/// One timed stage of one frame.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StageTiming {
    pub stage: String,
    /// Wall time, nanoseconds (monotonic clock).
    pub wall_ns: u64,
    /// Time-stamp-counter cycles, where the CPU has one (x86_64); `None` elsewhere.
    pub cycles: Option<u64>,
}

impl StageTiming {
    /// Wall time in milliseconds.
    pub fn wall_ms(&self) -> f64 {
        self.wall_ns as f64 / 1e6
    }
}

pub use parallax_bench::clock::cycle_counter;

/// Times closures and collects the timings in order.
#[derive(Clone, Debug, Default)]
pub struct Instrument {
    timings: Vec<StageTiming>,
}

impl Instrument {
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs `f`, records its wall time and cycles under `stage`, returns its result.
    pub fn time<T>(&mut self, stage: &str, f: impl FnOnce() -> T) -> T {
        let (value, timing) = time_stage(stage, f);
        self.timings.push(timing);
        value
    }

    pub fn timings(&self) -> &[StageTiming] {
        &self.timings
    }

    pub fn into_timings(self) -> Vec<StageTiming> {
        self.timings
    }

    /// Sum of the wall times, nanoseconds.
    pub fn total_ns(&self) -> u64 {
        self.timings.iter().map(|t| t.wall_ns).sum()
    }
}

/// Times one closure.
pub fn time_stage<T>(stage: &str, f: impl FnOnce() -> T) -> (T, StageTiming) {
    let c0 = cycle_counter();
    let t0 = Instant::now();
    let value = f();
    let wall_ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
    let cycles = match (c0, cycle_counter()) {
        (Some(a), Some(b)) => Some(b.wrapping_sub(a)),
        _ => None,
    };
    (
        value,
        StageTiming {
            stage: stage.to_string(),
            wall_ns,
            cycles,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_grows_with_work_and_keeps_order() {
        let mut inst = Instrument::new();
        let a = inst.time("small", || (0..10u64).sum::<u64>());
        let b = inst.time("large", || {
            (0..2_000_000u64).map(std::hint::black_box).sum::<u64>()
        });
        assert_eq!(a, 45);
        assert!(b > 0);
        let t = inst.timings();
        assert_eq!(t.len(), 2);
        assert_eq!(
            (t[0].stage.as_str(), t[1].stage.as_str()),
            ("small", "large")
        );
        assert!(t[1].wall_ns > t[0].wall_ns);
        if cfg!(target_arch = "x86_64") {
            assert!(t[1].cycles.unwrap() > t[0].cycles.unwrap());
        }
        assert_eq!(inst.total_ns(), t[0].wall_ns + t[1].wall_ns);
    }
}
