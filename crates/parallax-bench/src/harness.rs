//! The 100-best harness: per-run samples of each (size, stage), as the stereo engine's
//! instrumentation measured them, reduced to min / median / max ms and min cycles.
//! It keeps the minimum because noise (interrupts, other processes) only ever adds time.

use crate::{ImageSize, StageResult};

/// One timed execution of one stage, as the engine's instrumentation reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageSample {
    pub ms: f64,
    /// CPU time-stamp-counter cycles, where the CPU has a TSC.
    pub cycles: Option<u64>,
}

/// Collects samples per size and stage, in the order they are first recorded.
#[derive(Debug, Default)]
pub struct Harness {
    series: Vec<(ImageSize, String, Vec<StageSample>)>,
}

impl Harness {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one sample of `stage` at `size`.
    pub fn record(&mut self, size: ImageSize, stage: &str, sample: StageSample) {
        match self
            .series
            .iter_mut()
            .find(|(s, st, _)| *s == size && st == stage)
        {
            Some((_, _, samples)) => samples.push(sample),
            None => self.series.push((size, stage.to_string(), vec![sample])),
        }
    }

    /// The number of samples recorded for `stage` at `size`.
    pub fn count(&self, size: ImageSize, stage: &str) -> usize {
        self.series
            .iter()
            .find(|(s, st, _)| *s == size && st == stage)
            .map_or(0, |(_, _, v)| v.len())
    }

    /// The statistics of every series (series with no sample are skipped).
    pub fn results(&self) -> Vec<StageResult> {
        self.series
            .iter()
            .filter_map(|(size, stage, samples)| summarize(*size, stage, samples))
            .collect()
    }
}

/// Min / median / max ms and min cycles of a series; `None` when it is empty.
pub fn summarize(size: ImageSize, stage: &str, samples: &[StageSample]) -> Option<StageResult> {
    let mut ms: Vec<f64> = samples
        .iter()
        .map(|s| s.ms)
        .filter(|t| t.is_finite())
        .collect();
    if ms.is_empty() {
        return None;
    }
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    let median_ms = crate::stats::median_of_sorted(&ms);
    Some(StageResult {
        size: size.to_string(),
        columns: size.width,
        rows: size.height,
        stage: stage.to_string(),
        min_ms: ms[0],
        median_ms,
        max_ms: ms[n - 1],
        min_cycles: samples.iter().filter_map(|s| s.cycles).min(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(ms: f64, cycles: u64) -> StageSample {
        StageSample {
            ms,
            cycles: Some(cycles),
        }
    }

    #[test]
    fn keeps_minimum_median_and_maximum() {
        let size = ImageSize::new(320, 240);
        let mut h = Harness::new();
        for (ms, cyc) in [(3.0, 300), (1.0, 120), (2.0, 100), (9.0, 900)] {
            h.record(size, "disparity", sample(ms, cyc));
        }
        h.record(size, "rectify", sample(0.5, 50));
        assert_eq!(h.count(size, "disparity"), 4);
        let r = h.results();
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].stage, "disparity");
        assert_eq!((r[0].min_ms, r[0].median_ms, r[0].max_ms), (1.0, 2.5, 9.0));
        // The fewest cycles need not come from the fastest wall-clock run.
        assert_eq!(r[0].min_cycles, Some(100));
        assert_eq!(r[1].median_ms, 0.5);
    }

    #[test]
    fn odd_count_median_and_missing_cycles() {
        let size = ImageSize::new(80, 60);
        let s: Vec<StageSample> = [5.0, 1.0, 3.0]
            .iter()
            .map(|&ms| StageSample { ms, cycles: None })
            .collect();
        let r = summarize(size, "terrain", &s).unwrap();
        assert_eq!(r.median_ms, 3.0);
        assert_eq!(r.min_cycles, None);
        assert!(summarize(size, "terrain", &[]).is_none());
    }
}
