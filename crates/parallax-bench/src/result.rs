//! Benchmark result JSON: `machine`, `runs`, `threads`, `results` (one object per size
//! and stage with min / median / max ms and min cycles). Reading validates and names the file.

use std::path::{Path, PathBuf};

use crate::{BenchError, ImageSize, MachineInfo};

/// The paper's three instrumented engine stages, then the terrain mapper.
pub const STAGE_RECTIFY: &str = "rectify";
pub const STAGE_DISPARITY: &str = "disparity";
pub const STAGE_POINT_CLOUD: &str = "point_cloud";
pub const STAGE_TERRAIN: &str = "terrain";
/// The stages whose sum is the paper's T_stereo.
pub const STEREO_STAGES: [&str; 3] = [STAGE_RECTIFY, STAGE_DISPARITY, STAGE_POINT_CLOUD];
/// Derived row: the sum of the stereo stages (the paper's T_stereo).
pub const STAGE_STEREO: &str = "stereo";
/// Derived row: the sum of every measured stage.
pub const STAGE_TOTAL: &str = "total";

/// One size and stage of a benchmark: the 100-best minimum and the spread.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageResult {
    /// `COLUMNSxROWS`, e.g. `"320x240"`.
    pub size: String,
    pub columns: usize,
    pub rows: usize,
    /// `rectify`, `disparity`, `point_cloud` or `terrain`.
    pub stage: String,
    pub min_ms: f64,
    pub median_ms: f64,
    pub max_ms: f64,
    /// Fewest CPU time-stamp-counter cycles over the runs (`null` without a TSC).
    pub min_cycles: Option<u64>,
}

impl StageResult {
    pub fn image_size(&self) -> ImageSize {
        ImageSize::new(self.columns, self.rows)
    }
}

/// The matcher's density at one size: the fraction of the left image's pixels that carry a
/// valid disparity (every pixel counts, borders and occlusions included), measured on the
/// benchmark's input. It is the ρ the acuity model of `parallax design` needs
/// (`camera.disparity_density`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DensityResult {
    /// `COLUMNSxROWS`.
    pub size: String,
    pub columns: usize,
    pub rows: usize,
    /// Valid pixels / all pixels, in [0, 1].
    pub valid_fraction: f64,
}

impl DensityResult {
    pub fn image_size(&self) -> ImageSize {
        ImageSize::new(self.columns, self.rows)
    }
}

/// `640x480 90.0 %, 320x240 90.2 %` from `(size, valid fraction)` pairs: the densities of a
/// report or of a fit, on one line.
pub fn density_line<'a>(sizes: impl IntoIterator<Item = (&'a str, f64)>) -> String {
    sizes
        .into_iter()
        .map(|(size, fraction)| format!("{size} {:.1} %", 100.0 * fraction))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A whole benchmark run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchReport {
    pub machine: MachineInfo,
    /// Runs per size and stage (the paper: 100).
    pub runs: usize,
    /// Matcher worker threads.
    pub threads: usize,
    /// What was measured (input pair or built-in scene, matcher settings); informative.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<serde_json::Value>,
    pub results: Vec<StageResult>,
    /// The disparity algorithm measured (`bm`, `sgm`); absent in files written before it was
    /// recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub algorithm: Option<String>,
    /// The matcher's density per size (absent in older files).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub density: Vec<DensityResult>,
}

impl BenchReport {
    /// Reads and validates a result file.
    pub fn load(path: &Path) -> Result<Self, BenchError> {
        let text = std::fs::read_to_string(path).map_err(|source| BenchError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates result JSON; `path` names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, BenchError> {
        let report: Self = serde_json::from_str(text).map_err(|source| BenchError::Parse {
            path: path.to_path_buf(),
            source,
        })?;
        report.validate(path)?;
        Ok(report)
    }

    /// Writes pretty JSON.
    pub fn save(&self, path: &Path) -> Result<(), BenchError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| BenchError::Encode {
            what: "benchmark result",
            source: Box::new(e),
        })?;
        let text = text + "\n";
        parallax_image::atomic::write_file_atomically(path, text.as_bytes()).map_err(|source| {
            BenchError::Io {
                path: PathBuf::from(path),
                source,
            }
        })
    }

    /// Checks what `parallax fit` relies on: runs ≥ 1, at least one result, sizes that agree
    /// with columns/rows, finite ordered times, and no size/stage given twice.
    pub fn validate(&self, path: &Path) -> Result<(), BenchError> {
        if self.runs == 0 {
            return Err(BenchError::invalid(
                path,
                "`runs` is 0: no runs were measured",
            ));
        }
        if self.results.is_empty() {
            return Err(BenchError::invalid(
                path,
                "`results` is empty: nothing was measured",
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, r) in self.results.iter().enumerate() {
            let at = format!("results[{i}] ({} {})", r.size, r.stage);
            let parsed = ImageSize::parse(&r.size).map_err(|e| BenchError::Entry {
                path: path.to_path_buf(),
                at: at.clone(),
                source: Box::new(BenchError::Size(e)),
            })?;
            if parsed != r.image_size() {
                return Err(BenchError::invalid(
                    path,
                    format!(
                        "{at}: size says {parsed} but columns x rows is {}x{}",
                        r.columns, r.rows
                    ),
                ));
            }
            if r.stage.trim().is_empty() {
                return Err(BenchError::invalid(path, format!("{at}: `stage` is empty")));
            }
            let times = [r.min_ms, r.median_ms, r.max_ms];
            if times.iter().any(|t| !t.is_finite() || *t < 0.0) {
                return Err(BenchError::invalid(
                    path,
                    format!("{at}: times must be finite and ≥ 0 ms, got {times:?}"),
                ));
            }
            if !(r.min_ms <= r.median_ms && r.median_ms <= r.max_ms) {
                return Err(BenchError::invalid(
                    path,
                    format!("{at}: expected min_ms ≤ median_ms ≤ max_ms, got {times:?}"),
                ));
            }
            if !seen.insert((r.size.clone(), r.stage.clone())) {
                return Err(BenchError::invalid(path, format!("{at}: given twice")));
            }
        }
        let mut seen_density = std::collections::BTreeSet::new();
        for (i, d) in self.density.iter().enumerate() {
            let at = format!("density[{i}] ({})", d.size);
            let parsed = ImageSize::parse(&d.size).map_err(|e| BenchError::Entry {
                path: path.to_path_buf(),
                at: at.clone(),
                source: Box::new(BenchError::Size(e)),
            })?;
            if parsed != d.image_size() {
                return Err(BenchError::invalid(
                    path,
                    format!(
                        "{at}: size says {parsed} but columns x rows is {}x{}",
                        d.columns, d.rows
                    ),
                ));
            }
            if !(d.valid_fraction.is_finite() && (0.0..=1.0).contains(&d.valid_fraction)) {
                return Err(BenchError::invalid(
                    path,
                    format!(
                        "{at}: `valid_fraction` = {} is not a fraction: allowed 0 <= valid_fraction <= 1",
                        d.valid_fraction
                    ),
                ));
            }
            if !seen_density.insert(d.image_size()) {
                return Err(BenchError::invalid(path, format!("{at}: given twice")));
            }
        }
        Ok(())
    }

    /// The measured density (valid fraction) at one size, when recorded.
    pub fn density_at(&self, size: ImageSize) -> Option<f64> {
        self.density
            .iter()
            .find(|d| d.image_size() == size)
            .map(|d| d.valid_fraction)
    }

    /// The distinct sizes, in the order they first appear.
    pub fn sizes(&self) -> Vec<ImageSize> {
        let mut out: Vec<ImageSize> = Vec::new();
        for r in &self.results {
            if !out.contains(&r.image_size()) {
                out.push(r.image_size());
            }
        }
        out
    }

    /// The distinct measured stages, in the order they first appear.
    pub fn stages(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.results {
            if !out.contains(&r.stage) {
                out.push(r.stage.clone());
            }
        }
        out
    }

    /// The result of one size and stage.
    pub fn get(&self, size: ImageSize, stage: &str) -> Option<&StageResult> {
        self.results
            .iter()
            .find(|r| r.image_size() == size && r.stage == stage)
    }

    /// The minimum time of a stage or of a derived row (`stereo`, `total`) at one size.
    /// Derived rows sum the stage minima, as the paper's T_stereo does.
    pub fn min_ms(&self, size: ImageSize, stage: &str) -> Option<f64> {
        self.sum_of(size, stage, |r| r.min_ms)
    }

    /// Like [`Self::min_ms`] for the minimum cycle counts.
    pub fn min_cycles(&self, size: ImageSize, stage: &str) -> Option<u64> {
        let rows = self.rows_of(size, stage);
        if rows.is_empty() {
            return None;
        }
        rows.iter().map(|r| r.min_cycles).sum()
    }

    /// Whether this report has a stereo row distinct from the total (i.e. has terrain or
    /// stages beyond the stereo engine's).
    pub fn has_non_stereo_stages(&self) -> bool {
        self.results
            .iter()
            .any(|r| !STEREO_STAGES.contains(&r.stage.as_str()))
    }

    fn rows_of(&self, size: ImageSize, stage: &str) -> Vec<&StageResult> {
        self.results
            .iter()
            .filter(|r| r.image_size() == size)
            .filter(|r| match stage {
                STAGE_TOTAL => true,
                STAGE_STEREO => STEREO_STAGES.contains(&r.stage.as_str()),
                s => r.stage == s,
            })
            .collect()
    }

    fn sum_of(&self, size: ImageSize, stage: &str, f: impl Fn(&StageResult) -> f64) -> Option<f64> {
        let rows = self.rows_of(size, stage);
        (!rows.is_empty()).then(|| rows.iter().map(|r| f(r)).sum())
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_bad_size_names_file_and_entry_and_keeps_the_size_error_as_its_source() {
        let text = r#"{"machine": {}, "runs": 1, "threads": 1,
            "results": [{"size": "big", "columns": 320, "rows": 240,
            "stage": "disparity", "min_ms": 1.0, "median_ms": 1.0, "max_ms": 1.0,
            "min_cycles": null}]}"#;
        let err = BenchReport::from_json(text, Path::new("r.json")).unwrap_err();
        assert_eq!(err.to_string(), "r.json: results[0] (big disparity)");
        let cause = err.source().map(ToString::to_string).unwrap_or_default();
        assert!(cause.starts_with("size \"big\" is not"), "{cause}");
    }

    const ONE_RESULT: &str = r#""results": [{"size": "320x240", "columns": 320, "rows": 240,
            "stage": "disparity", "min_ms": 1.0, "median_ms": 1.0, "max_ms": 1.0,
            "min_cycles": null}]"#;

    #[test]
    fn density_is_read_when_present_and_optional_in_older_files() {
        let old = format!(r#"{{"machine": {{}}, "runs": 1, "threads": 1, {ONE_RESULT}}}"#);
        let report = BenchReport::from_json(&old, Path::new("old.json")).unwrap();
        assert!(report.density.is_empty() && report.algorithm.is_none());
        assert_eq!(report.density_at(ImageSize::new(320, 240)), None);
        let new = format!(
            r#"{{"machine": {{}}, "runs": 1, "threads": 1, {ONE_RESULT}, "algorithm": "sgm",
            "density": [{{"size": "320x240", "columns": 320, "rows": 240, "valid_fraction": 0.75}}]}}"#
        );
        let report = BenchReport::from_json(&new, Path::new("new.json")).unwrap();
        assert_eq!(report.algorithm.as_deref(), Some("sgm"));
        assert_eq!(report.density_at(ImageSize::new(320, 240)), Some(0.75));
        assert_eq!(report.density_at(ImageSize::new(160, 120)), None);
    }

    #[test]
    fn a_density_outside_zero_to_one_is_an_error_naming_the_entry() {
        for bad in ["1.5", "-0.1"] {
            let text = format!(
                r#"{{"machine": {{}}, "runs": 1, "threads": 1, {ONE_RESULT},
                "density": [{{"size": "320x240", "columns": 320, "rows": 240, "valid_fraction": {bad}}}]}}"#
            );
            let err = BenchReport::from_json(&text, Path::new("r.json")).unwrap_err();
            let msg = err.to_string();
            assert!(
                msg.contains("density[0]") && msg.contains("valid_fraction"),
                "{msg}"
            );
        }
    }
}
