//! What the loop measured (`parallax run --json`): frames in and out, drops, each stage's
//! median and worst time, end-to-end latency (a frame's arrival to its map written) and
//! throughput.

use std::collections::BTreeMap;

use parallax_bench::stats::median;
use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
pub struct StageSummary {
    pub stage: String,
    pub median_ms: f64,
    pub max_ms: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct LatencySummary {
    pub median_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct LoopReport {
    pub frames_in: usize,
    pub frames_out: usize,
    pub dropped: usize,
    pub realtime: bool,
    pub stages: Vec<StageSummary>,
    pub latency: LatencySummary,
    /// Frames out per second of wall time, first arrival to last map.
    pub fps: f64,
    pub wall_s: f64,
    /// The slowest stage's rate (1000 / its median ms): what overlapping stages can reach.
    pub slowest_stage_fps: f64,
    /// Input the source left out (counted skips), in all and by reason.
    pub skipped: usize,
    pub skip_reasons: BTreeMap<String, usize>,
    /// The error that ended the source early (a corrupt or truncated bag, a frame that
    /// could not be read); the frames before it went through.
    pub source_error: Option<String>,
    /// Messages written per topic of `--out-bag` (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_bag: Option<BTreeMap<String, u64>>,
}

/// Summary of one stage's samples.
pub(crate) fn stage_summary(stage: &str, ms: &[f64]) -> StageSummary {
    StageSummary {
        stage: stage.to_string(),
        median_ms: if ms.is_empty() { 0.0 } else { median(ms) },
        max_ms: ms.iter().copied().fold(0.0, f64::max),
    }
}

/// Median, 99th percentile (nearest rank) and worst of `ms`.
pub(crate) fn latency_summary(ms: &[f64]) -> LatencySummary {
    if ms.is_empty() {
        return LatencySummary {
            median_ms: 0.0,
            p99_ms: 0.0,
            max_ms: 0.0,
        };
    }
    let mut sorted = ms.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((0.99 * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    LatencySummary {
        median_ms: median(ms),
        p99_ms: sorted[rank],
        max_ms: sorted[sorted.len() - 1],
    }
}
