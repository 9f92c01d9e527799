//! Shared helpers: synthetic benchmark reports with known α, β and exponent.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use parallax_bench::{BenchReport, ClockedReport, ImageSize, MachineInfo, StageResult};

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

pub fn machine(clock_mhz: f64) -> MachineInfo {
    MachineInfo {
        cpu_model: "synthetic".into(),
        logical_cores: 1,
        clock_mhz: Some(clock_mhz),
        clock_period_ns: None,
        clock_source: "test".into(),
        tsc_mhz: None,
        os: "test".into(),
        parallax_version: "test".into(),
        git_commit: None,
    }
}

/// A stage of a synthetic law: T = (alpha·T_clk + beta) · (pixels / 76 800)^k.
pub struct Law {
    pub stage: &'static str,
    pub alpha_ms_per_ns: f64,
    pub beta_ms: f64,
    pub exponent: f64,
}

pub fn law_ms(law: &Law, clock_mhz: f64, size: ImageSize) -> f64 {
    let scale = (size.pixels() as f64 / 76_800.0).powf(law.exponent);
    (law.alpha_ms_per_ns * 1000.0 / clock_mhz + law.beta_ms) * scale
}

/// A report at one clock; `noise(i)` (ms) is added to the i-th result's minimum.
pub fn report(
    clock_mhz: f64,
    sizes: &[ImageSize],
    laws: &[Law],
    noise: impl Fn(usize) -> f64,
) -> BenchReport {
    let mut results = Vec::new();
    for &size in sizes {
        for law in laws {
            let ms = law_ms(law, clock_mhz, size) + noise(results.len());
            results.push(StageResult {
                size: size.to_string(),
                columns: size.width,
                rows: size.height,
                stage: law.stage.into(),
                min_ms: ms,
                median_ms: ms * 1.1,
                max_ms: ms * 1.5,
                min_cycles: Some((ms * clock_mhz * 1000.0) as u64),
            });
        }
    }
    BenchReport {
        machine: machine(clock_mhz),
        runs: 100,
        threads: 1,
        input: None,
        results,
        algorithm: None,
        density: Vec::new(),
    }
}

pub fn clocked(name: &str, report: BenchReport) -> ClockedReport {
    ClockedReport::new(PathBuf::from(name), report, None).unwrap()
}

pub fn paper_sizes() -> Vec<ImageSize> {
    vec![
        ImageSize::new(640, 480),
        ImageSize::new(320, 240),
        ImageSize::new(160, 120),
        ImageSize::new(80, 60),
    ]
}
