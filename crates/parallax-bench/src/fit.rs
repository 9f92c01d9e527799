//! The fits: α and β of eq. 5 (T = α·T_clk + β) per size and stage by least squares over
//! clock speeds, the exponent k of T ∝ pixels^k per stage (eq. 8 says k = 1) by log-log
//! least squares over sizes, and the measured terrain factor that replaces eq. 18's 3.

use std::collections::BTreeSet;
use std::path::PathBuf;

use crate::stats::{least_squares, rms, LineFit};
use crate::{
    BenchError, BenchReport, ImageSize, STAGE_STEREO, STAGE_TERRAIN, STAGE_TOTAL, STEREO_STAGES,
};

/// Eq. 8 "holds" for a stage when its fitted exponent is within this of 1.
pub const EQ8_TOLERANCE: f64 = 0.15;
/// The paper measured α and β at 320x240; the profile prefers that size when present.
pub const PAPER_REFERENCE_SIZE: ImageSize = ImageSize {
    width: 320,
    height: 240,
};
/// Two clock periods closer than this (relative) count as one clock speed.
const SAME_CLOCK_RELATIVE: f64 = 1e-6;

/// A result file with the clock it was measured at.
#[derive(Clone, Debug)]
pub struct ClockedReport {
    pub path: PathBuf,
    pub report: BenchReport,
    pub clock_mhz: f64,
    /// T_clk in ns (1000 / MHz, or the period the source states).
    pub clock_period_ns: f64,
}

impl ClockedReport {
    /// Attaches a clock: `clock_mhz_override` (from `--clock-mhz`) wins over the file's own
    /// `machine.clock_mhz` / `machine.clock_period_ns`.
    pub fn new(
        path: PathBuf,
        report: BenchReport,
        clock_mhz_override: Option<f64>,
    ) -> Result<Self, BenchError> {
        let (clock_mhz, clock_period_ns) = match clock_mhz_override {
            Some(mhz) if mhz.is_finite() && mhz > 0.0 => (mhz, 1000.0 / mhz),
            Some(mhz) => {
                return Err(BenchError::invalid(
                    &path,
                    format!("clock {mhz} MHz given for this file must be a positive number"),
                ))
            }
            None => match (report.machine.clock_period_ns(), report.machine.clock_mhz) {
                (Some(period), mhz) => (mhz.unwrap_or(1000.0 / period), period),
                (None, _) => {
                    return Err(BenchError::invalid(
                        &path,
                        "machine.clock_mhz is missing or not positive: the file's clock must be given with it",
                    ))
                }
            },
        };
        Ok(Self {
            path,
            report,
            clock_mhz,
            clock_period_ns,
        })
    }

    fn name(&self) -> String {
        self.path.display().to_string()
    }
}

/// α and β of one size and stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageFit {
    pub size: String,
    pub columns: usize,
    pub rows: usize,
    /// A measured stage, `stereo` (rectify + disparity + point_cloud, the paper's T_stereo;
    /// only listed when other stages were measured too) or `total` (all stages).
    pub stage: String,
    pub alpha_ms_per_ns: f64,
    pub beta_ms: f64,
    /// RMS of the fit's residuals over the clock speeds (0 through two points).
    pub residual_ms: f64,
    /// Clock speeds (files) fitted.
    pub points: usize,
}

/// The exponent k of T ∝ pixels^k for one stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScalingFit {
    pub stage: String,
    pub exponent: f64,
    /// |k − 1| ≤ `tolerance`: the paper's eq. 8 holds for this stage.
    pub holds_eq8: bool,
    pub tolerance: f64,
    /// Sizes fitted (per file; one common slope, one intercept per file).
    pub sizes: usize,
    /// RMS residual of ln(ms).
    pub residual_ln: f64,
}

/// The measured terrain factor (stereo + terrain) / stereo at one size.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerrainFactor {
    pub size: String,
    pub factor: f64,
    /// Mean over files of the stereo and terrain minima at that size.
    pub stereo_ms: f64,
    pub terrain_ms: f64,
}

/// One input of a fit, as reported.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitInput {
    pub file: String,
    pub clock_mhz: f64,
    pub clock_period_ns: f64,
}

/// The matcher's density at one size, averaged over the files that recorded it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DensityFit {
    pub size: String,
    /// Mean valid fraction (valid pixels / all pixels) over the files.
    pub valid_fraction: f64,
    /// Files that recorded it at this size.
    pub files: usize,
}

/// The algorithm the files measured: the one they name (they must agree), `None` when none
/// names one (files written before it was recorded).
pub fn common_algorithm(inputs: &[ClockedReport]) -> Result<Option<String>, BenchError> {
    let mut found: Option<(&str, String)> = None;
    for input in inputs {
        let Some(algorithm) = input.report.algorithm.as_deref() else {
            continue;
        };
        match &found {
            None => found = Some((algorithm, input.name())),
            Some((first, first_file)) if *first != algorithm => {
                return Err(BenchError::invalid(
                    &input.path,
                    format!(
                        "it measured algorithm `{algorithm}` but {first_file} measured `{first}`: \
                         one fit (one profile) must come from one matcher; fit each algorithm's files separately"
                    ),
                ))
            }
            Some(_) => {}
        }
    }
    Ok(found.map(|(a, _)| a.to_string()))
}

/// The density per size, averaged over the files; only sizes every file recorded.
pub fn density_by_size(inputs: &[ClockedReport]) -> Vec<DensityFit> {
    let Some(first) = inputs.first() else {
        return Vec::new();
    };
    first
        .report
        .sizes()
        .into_iter()
        .filter_map(|size| {
            let values: Vec<f64> = inputs
                .iter()
                .map(|i| i.report.density_at(size))
                .collect::<Option<Vec<f64>>>()?;
            Some(DensityFit {
                size: size.to_string(),
                valid_fraction: values.iter().sum::<f64>() / values.len() as f64,
                files: values.len(),
            })
        })
        .collect()
}

/// Everything `parallax fit` reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    pub inputs: Vec<FitInput>,
    /// α, β per size and stage (empty when only the scaling was asked for).
    pub fits: Vec<StageFit>,
    pub scaling: Vec<ScalingFit>,
    pub eq8_tolerance: f64,
    pub terrain_factor: Option<TerrainFactor>,
    /// What could not be computed, and why.
    pub notes: Vec<String>,
    /// True when β was assumed 0 rather than fitted.
    pub beta_assumed_zero: bool,
    /// The disparity algorithm the files measured (`bm`, `sgm`), when they record it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub algorithm: Option<String>,
    /// The matcher's density per size (empty when the files do not record it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub density: Vec<DensityFit>,
}

/// Fails, naming the file, when the files do not hold the same sizes and stages.
pub fn check_consistent(inputs: &[ClockedReport]) -> Result<(), BenchError> {
    let Some(first) = inputs.first() else {
        return Err(BenchError::Fit("no result files given".into()));
    };
    let sizes_of = |r: &BenchReport| -> BTreeSet<ImageSize> { r.sizes().into_iter().collect() };
    let stages_of = |r: &BenchReport| -> BTreeSet<String> { r.stages().into_iter().collect() };
    let keys_of = |r: &BenchReport| -> BTreeSet<(ImageSize, String)> {
        r.results
            .iter()
            .map(|x| (x.image_size(), x.stage.clone()))
            .collect()
    };
    let list = |s: &BTreeSet<ImageSize>| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    for other in &inputs[1..] {
        let (a, b) = (sizes_of(&first.report), sizes_of(&other.report));
        if a != b {
            return Err(BenchError::invalid(
                &other.path,
                format!(
                    "sizes {:?} do not match {:?} of {}: every file must measure the same sizes",
                    list(&b),
                    list(&a),
                    first.name()
                ),
            ));
        }
        let (a, b) = (stages_of(&first.report), stages_of(&other.report));
        if a != b {
            return Err(BenchError::invalid(
                &other.path,
                format!(
                    "stages {b:?} do not match {a:?} of {}: every file must measure the same stages",
                    first.name()
                ),
            ));
        }
        if keys_of(&first.report) != keys_of(&other.report) {
            return Err(BenchError::invalid(
                &other.path,
                format!(
                    "its (size, stage) pairs differ from those of {}: every stage must be measured at every size",
                    first.name()
                ),
            ));
        }
    }
    Ok(())
}

/// The stages a fit reports: the measured ones, `stereo` when other stages are present, `total`.
pub fn fitted_stages(report: &BenchReport) -> Vec<String> {
    let mut stages = report.stages();
    let has_stereo = stages.iter().any(|s| STEREO_STAGES.contains(&s.as_str()));
    if report.has_non_stereo_stages() && has_stereo {
        stages.push(STAGE_STEREO.to_string());
    }
    stages.push(STAGE_TOTAL.to_string());
    stages
}

/// The distinct clock periods (ns) of the inputs.
pub fn distinct_clocks_ns(inputs: &[ClockedReport]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for i in inputs {
        let p = i.clock_period_ns;
        if !out
            .iter()
            .any(|q| (q - p).abs() <= SAME_CLOCK_RELATIVE * p.abs())
        {
            out.push(p);
        }
    }
    out
}

/// How `fit_all` gets α and β.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlphaBetaMode {
    /// Least squares over ≥ 2 clock speeds (eq. 5, as the paper did with two laptops).
    LeastSquares,
    /// One clock speed is enough: assume β = 0 (all time scales with T_clk) and fit α
    /// through the origin. Conservative for slower clocks, optimistic for faster ones.
    AssumeBetaZero,
    /// Do not fit α and β (scaling exponents and terrain factor only).
    Skip,
}

/// α, β per size and stage; needs ≥ 2 clock speeds and consistent files.
pub fn fit_clock(inputs: &[ClockedReport]) -> Result<Vec<StageFit>, BenchError> {
    check_consistent(inputs)?;
    let clocks = distinct_clocks_ns(inputs);
    if clocks.len() < 2 {
        let files: Vec<String> = inputs.iter().map(|i| i.name()).collect();
        let mhz = inputs.first().map_or(0.0, |i| i.clock_mhz);
        return Err(BenchError::Fit(format!(
            "α and β need results at two or more clock speeds, but all {} file(s) ({}) are at one clock ({mhz:.1} MHz); \
             the scaling exponents and the terrain factor need only one clock",
            files.len(),
            files.join(", ")
        )));
    }
    fit_each(inputs, |points, stage, size| {
        least_squares(points).ok_or_else(|| {
            BenchError::Fit(format!("cannot fit {stage} at {size}: clocks coincide"))
        })
    })
}

/// α per size and stage with β = 0 (least squares through the origin); any number of clocks.
pub fn fit_clock_beta_zero(inputs: &[ClockedReport]) -> Result<Vec<StageFit>, BenchError> {
    check_consistent(inputs)?;
    fit_each(inputs, |points, _, _| {
        let sxx: f64 = points.iter().map(|p| p.0 * p.0).sum();
        let sxy: f64 = points.iter().map(|p| p.0 * p.1).sum();
        let slope = sxy / sxx;
        let residuals: Vec<f64> = points.iter().map(|p| p.1 - slope * p.0).collect();
        Ok(LineFit {
            slope,
            intercept: 0.0,
            residual_rms: rms(&residuals),
            points: points.len(),
        })
    })
}

/// Fits a line per size and stage through the (T_clk, min ms) points of the files.
fn fit_each(
    inputs: &[ClockedReport],
    fit: impl Fn(&[(f64, f64)], &str, ImageSize) -> Result<LineFit, BenchError>,
) -> Result<Vec<StageFit>, BenchError> {
    let first = &inputs
        .first()
        .ok_or_else(|| BenchError::Fit("no result files given".into()))?
        .report;
    let mut fits = Vec::new();
    for size in first.sizes() {
        for stage in fitted_stages(first) {
            let mut points = Vec::with_capacity(inputs.len());
            for input in inputs {
                let ms = input.report.min_ms(size, &stage).ok_or_else(|| {
                    BenchError::invalid(&input.path, format!("no {stage} result at {size}"))
                })?;
                points.push((input.clock_period_ns, ms));
            }
            let line = fit(&points, &stage, size)?;
            fits.push(StageFit {
                size: size.to_string(),
                columns: size.width,
                rows: size.height,
                stage,
                alpha_ms_per_ns: line.slope,
                beta_ms: line.intercept,
                residual_ms: line.residual_rms,
                points: line.points,
            });
        }
    }
    Ok(fits)
}

/// The exponent k per stage from the sizes: one common log-log slope over all files, each
/// file with its own intercept (its clock). Stages with a non-positive time are skipped.
/// Empty when fewer than two sizes were measured.
pub fn fit_scaling(inputs: &[ClockedReport]) -> Result<Vec<ScalingFit>, BenchError> {
    check_consistent(inputs)?;
    let first = &inputs[0].report;
    let sizes = first.sizes();
    if sizes.len() < 2 {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    'stage: for stage in fitted_stages(first) {
        // Centre each file's points on its own mean, then fit one slope through the origin.
        let (mut sxx, mut sxy, mut residual_terms) = (0.0, 0.0, Vec::new());
        for input in inputs {
            let mut pts = Vec::with_capacity(sizes.len());
            for &size in &sizes {
                match input.report.min_ms(size, &stage) {
                    Some(ms) if ms > 0.0 => pts.push(((size.pixels() as f64).ln(), ms.ln())),
                    _ => continue 'stage,
                }
            }
            let n = pts.len() as f64;
            let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
            for (x, y) in &pts {
                sxx += (x - mx).powi(2);
                sxy += (x - mx) * (y - my);
            }
            residual_terms.push((pts, mx, my));
        }
        if sxx <= 0.0 {
            continue;
        }
        let k = sxy / sxx;
        let (mut ss, mut n) = (0.0, 0usize);
        for (pts, mx, my) in &residual_terms {
            for (x, y) in pts {
                ss += (y - (my + k * (x - mx))).powi(2);
                n += 1;
            }
        }
        out.push(ScalingFit {
            stage,
            exponent: k,
            holds_eq8: (k - 1.0).abs() <= EQ8_TOLERANCE,
            tolerance: EQ8_TOLERANCE,
            sizes: sizes.len(),
            residual_ln: (ss / n.max(1) as f64).sqrt(),
        });
    }
    Ok(out)
}

/// The size a profile is written for: `requested` (must have been measured), else 320x240
/// when measured, else the measured size whose columns are nearest 320 (larger on a tie).
pub fn choose_reference(
    sizes: &[ImageSize],
    requested: Option<ImageSize>,
) -> Result<ImageSize, BenchError> {
    if let Some(r) = requested {
        return if sizes.contains(&r) {
            Ok(r)
        } else {
            Err(BenchError::Fit(format!(
                "reference size {r} was not measured (measured: {})",
                sizes
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        };
    }
    if sizes.contains(&PAPER_REFERENCE_SIZE) {
        return Ok(PAPER_REFERENCE_SIZE);
    }
    sizes
        .iter()
        .copied()
        .min_by_key(|s| {
            (
                s.width.abs_diff(PAPER_REFERENCE_SIZE.width),
                usize::MAX - s.width,
            )
        })
        .ok_or_else(|| BenchError::Fit("no sizes measured".into()))
}

/// (stereo + terrain) / stereo at `size`, from the minima averaged over the files;
/// `None` when terrain or the stereo stages were not measured.
pub fn terrain_factor(inputs: &[ClockedReport], size: ImageSize) -> Option<TerrainFactor> {
    let (mut stereo, mut terrain) = (0.0, 0.0);
    for input in inputs {
        stereo += input.report.min_ms(size, STAGE_STEREO)?;
        terrain += input.report.min_ms(size, STAGE_TERRAIN)?;
    }
    let n = inputs.len() as f64;
    let (stereo, terrain) = (stereo / n, terrain / n);
    (stereo > 0.0).then(|| TerrainFactor {
        size: size.to_string(),
        factor: (stereo + terrain) / stereo,
        stereo_ms: stereo,
        terrain_ms: terrain,
    })
}

/// Runs every fit: α and β as `mode` says (an error with one clock under
/// [`AlphaBetaMode::LeastSquares`]), the scaling exponents and the terrain factor.
pub fn fit_all(
    inputs: &[ClockedReport],
    mode: AlphaBetaMode,
    reference: Option<ImageSize>,
) -> Result<FitReport, BenchError> {
    check_consistent(inputs)?;
    let algorithm = common_algorithm(inputs)?;
    let density = density_by_size(inputs);
    let mut notes = Vec::new();
    let fits = match mode {
        AlphaBetaMode::LeastSquares => fit_clock(inputs)?,
        AlphaBetaMode::AssumeBetaZero => {
            notes.push(
                "β assumed 0 (all time scales with T_clk): α = T / T_clk; conservative for slower clocks, optimistic for faster ones"
                    .to_string(),
            );
            fit_clock_beta_zero(inputs)?
        }
        AlphaBetaMode::Skip => {
            notes.push("α and β not fitted (scaling only)".to_string());
            Vec::new()
        }
    };
    let scaling = fit_scaling(inputs)?;
    if scaling.is_empty() {
        notes.push("scaling exponents need two or more sizes; only one was measured".to_string());
    }
    let reference = choose_reference(&inputs[0].report.sizes(), reference)?;
    let terrain_factor = terrain_factor(inputs, reference);
    if terrain_factor.is_none() {
        notes.push(format!(
            "no terrain factor: `{STAGE_TERRAIN}` and the stereo stages were not all measured at {reference}"
        ));
    }
    Ok(FitReport {
        inputs: inputs
            .iter()
            .map(|i| FitInput {
                file: i.name(),
                clock_mhz: i.clock_mhz,
                clock_period_ns: i.clock_period_ns,
            })
            .collect(),
        fits,
        scaling,
        eq8_tolerance: EQ8_TOLERANCE,
        terrain_factor,
        notes,
        beta_assumed_zero: mode == AlphaBetaMode::AssumeBetaZero,
        algorithm,
        density,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_through_known_points() {
        let pts: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, 3.0 * i as f64 + 2.0)).collect();
        let f = least_squares(&pts).unwrap();
        assert!((f.slope - 3.0).abs() < 1e-12 && (f.intercept - 2.0).abs() < 1e-12);
        assert!(f.residual_rms < 1e-12);
        assert!(least_squares(&[(1.0, 2.0)]).is_none());
        assert!(least_squares(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
    }

    #[test]
    fn residual_is_rms() {
        // y = x fits (0,1),(1,0),(2,3),(3,2) with residuals ±1 around y = 0.6x + 0.6.
        let f = least_squares(&[(0.0, 1.0), (1.0, 0.0), (2.0, 3.0), (3.0, 2.0)]).unwrap();
        assert!((f.slope - 0.6).abs() < 1e-12);
        let expected =
            ((0.4f64.powi(2) + 1.2f64.powi(2) + 1.2f64.powi(2) + 0.4f64.powi(2)) / 4.0).sqrt();
        assert!((f.residual_rms - expected).abs() < 1e-12);
    }

    #[test]
    fn reference_prefers_the_papers_size() {
        let s = |c, r| ImageSize::new(c, r);
        let sizes = [s(640, 480), s(320, 240), s(80, 60)];
        assert_eq!(choose_reference(&sizes, None).unwrap(), s(320, 240));
        assert_eq!(
            choose_reference(&[s(640, 480), s(160, 120)], None).unwrap(),
            s(160, 120)
        );
        assert_eq!(
            choose_reference(&[s(480, 360), s(160, 120)], None).unwrap(),
            s(480, 360)
        );
        assert!(choose_reference(&sizes, Some(s(100, 100))).is_err());
    }
}
