//! The `[compute]` profile `parallax design --profile FILE` merges over a robot:
//! `alpha_ms_per_ns`, `beta_ms`, `reference_columns`, `reference_rows`, the measured
//! `terrain_factor` (when terrain was measured) and the fitted `scaling_exponent` (with two
//! or more sizes); `[camera] disparity_density` when the results recorded the matcher's
//! density at the reference size (the acuity model's ρ). `[fit]` and `[machine]` record
//! where the numbers came from; the design tool reads only `[fit] algorithm`, to label a
//! profile when profiles are compared.

use crate::{
    choose_reference, BenchError, FitReport, ImageSize, MachineInfo, STAGE_STEREO, STAGE_TOTAL,
};

/// Decimals kept in the profile: far finer than what 100-best timings resolve.
const COEFFICIENT_DECIMALS: i32 = 4;
const FACTOR_DECIMALS: i32 = 3;
/// The largest exponent `parallax design` accepts (`compute.scaling_exponent`).
const MAX_SCALING_EXPONENT: f64 = 4.0;
/// A density to 0.01 % of the pixels.
const DENSITY_DECIMALS: i32 = 4;

fn rounded(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}

/// The measured compute coefficients for one reference size.
#[derive(Clone, Debug, PartialEq)]
pub struct ComputeProfile {
    pub alpha_ms_per_ns: f64,
    pub beta_ms: f64,
    pub reference_size: ImageSize,
    /// (stereo + terrain) / stereo; `None` when terrain was not measured.
    pub terrain_factor: Option<f64>,
    /// Which fitted row gave α and β (`stereo`, or `total` when only stereo stages exist).
    pub stage: String,
    pub residual_ms: f64,
    /// β was assumed 0 (one clock speed) rather than fitted.
    pub beta_assumed_zero: bool,
    pub clocks_mhz: Vec<f64>,
    pub files: Vec<String>,
    pub scaling: Vec<(String, f64, bool)>,
    pub machine: Option<MachineInfo>,
    /// The disparity algorithm the results measured (`bm`, `sgm`), when recorded.
    pub algorithm: Option<String>,
    /// The matcher's valid fraction at the reference size, when recorded.
    pub disparity_density: Option<f64>,
    /// The valid fraction at every size that recorded it (size, fraction).
    pub density_by_size: Vec<(String, f64)>,
}

impl ComputeProfile {
    /// Picks the T_stereo fit at the reference size (see [`choose_reference`]).
    pub fn from_fit(
        fit: &FitReport,
        reference: Option<ImageSize>,
        machine: Option<MachineInfo>,
    ) -> Result<Self, BenchError> {
        let mut sizes: Vec<ImageSize> = Vec::new();
        for f in &fit.fits {
            let s = ImageSize::new(f.columns, f.rows);
            if !sizes.contains(&s) {
                sizes.push(s);
            }
        }
        if sizes.is_empty() {
            return Err(BenchError::Fit(
                "a profile needs α and β, which need results at two or more clock speeds".into(),
            ));
        }
        let reference_size = choose_reference(&sizes, reference)?;
        let at = |stage: &str| {
            fit.fits
                .iter()
                .find(|f| f.stage == stage && ImageSize::new(f.columns, f.rows) == reference_size)
        };
        let row = at(STAGE_STEREO)
            .or_else(|| at(STAGE_TOTAL))
            .ok_or_else(|| {
                BenchError::Fit(format!("no stereo or total fit at {reference_size}"))
            })?;
        // α is the time per ns of clock period: it cannot be negative (time would grow as
        // the clock rises). A fit that says so comes from mislabelled clocks or broken
        // timings, and `parallax design` would refuse the profile. α = 0 (time independent
        // of the clock) is degenerate but allowed, as the design schema allows it; the
        // comparison is at the profile's precision so that -1e-17 of rounding passes.
        let alpha = rounded(row.alpha_ms_per_ns, COEFFICIENT_DECIMALS);
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(BenchError::Fit(format!(
                "fitted alpha = {:.4} ms/ns for `{}` at {reference_size} is negative: the measured time grows as the clock rises (clocks {} MHz of {}); check each file's machine.clock_mhz (or the clock_mhz given for it) and its timings",
                row.alpha_ms_per_ns,
                row.stage,
                fit.inputs
                    .iter()
                    .map(|i| format!("{:.0}", i.clock_mhz))
                    .collect::<Vec<_>>()
                    .join(", "),
                fit.inputs
                    .iter()
                    .map(|i| i.file.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            )));
        }
        Ok(Self {
            alpha_ms_per_ns: row.alpha_ms_per_ns,
            beta_ms: row.beta_ms,
            reference_size,
            terrain_factor: fit
                .terrain_factor
                .as_ref()
                .filter(|t| t.size == reference_size.to_string())
                .map(|t| t.factor),
            stage: row.stage.clone(),
            residual_ms: row.residual_ms,
            beta_assumed_zero: fit.beta_assumed_zero,
            clocks_mhz: fit.inputs.iter().map(|i| i.clock_mhz).collect(),
            files: fit.inputs.iter().map(|i| i.file.clone()).collect(),
            scaling: fit
                .scaling
                .iter()
                .map(|s| (s.stage.clone(), s.exponent, s.holds_eq8))
                .collect(),
            machine,
            algorithm: fit.algorithm.clone(),
            disparity_density: fit
                .density
                .iter()
                .find(|d| d.size == reference_size.to_string())
                .map(|d| d.valid_fraction)
                // A matcher that found nothing (or < 0.005 %) gives no rho: `design` needs
                // a density above 0, so the key is left out rather than written as 0.
                .filter(|&v| rounded(v, DENSITY_DECIMALS) > 0.0),
            density_by_size: fit
                .density
                .iter()
                .map(|d| (d.size.clone(), d.valid_fraction))
                .collect(),
        })
    }

    /// The fitted exponent k of T ∝ pixels^k for the profile's stage, when the results had
    /// two or more sizes and k lies in the design's range (0 < k ≤ 4): `parallax design`
    /// scales α and β to other map sizes by it instead of eq. 8's k = 1.
    pub fn scaling_exponent(&self) -> Option<f64> {
        self.scaling
            .iter()
            .find(|(stage, _, _)| *stage == self.stage)
            .map(|(_, k, _)| rounded(*k, FACTOR_DECIMALS))
            .filter(|k| k.is_finite() && *k > 0.0 && *k <= MAX_SCALING_EXPONENT)
    }

    /// The profile as TOML text.
    pub fn to_toml(&self) -> Result<String, BenchError> {
        use toml::{Table, Value};
        let mut compute = Table::new();
        compute.insert(
            "alpha_ms_per_ns".into(),
            Value::Float(rounded(self.alpha_ms_per_ns, COEFFICIENT_DECIMALS)),
        );
        compute.insert(
            "beta_ms".into(),
            Value::Float(rounded(self.beta_ms, COEFFICIENT_DECIMALS)),
        );
        compute.insert(
            "reference_columns".into(),
            Value::Integer(i64::try_from(self.reference_size.width).unwrap_or(i64::MAX)),
        );
        compute.insert(
            "reference_rows".into(),
            Value::Integer(i64::try_from(self.reference_size.height).unwrap_or(i64::MAX)),
        );
        if let Some(t) = self.terrain_factor {
            compute.insert(
                "terrain_factor".into(),
                Value::Float(rounded(t, FACTOR_DECIMALS)),
            );
        }
        if let Some(k) = self.scaling_exponent() {
            compute.insert(
                "scaling_exponent".into(),
                Value::Float(rounded(k, FACTOR_DECIMALS)),
            );
        }
        let mut fit = Table::new();
        if let Some(algorithm) = &self.algorithm {
            fit.insert("algorithm".into(), Value::String(algorithm.clone()));
        }
        fit.insert("stage".into(), Value::String(self.stage.clone()));
        fit.insert(
            "reference_size".into(),
            Value::String(self.reference_size.to_string()),
        );
        fit.insert(
            "residual_ms".into(),
            Value::Float(rounded(self.residual_ms, COEFFICIENT_DECIMALS)),
        );
        let method = if self.beta_assumed_zero {
            "beta assumed 0 (one clock speed measured): alpha = T / T_clk"
        } else {
            "least squares over clock speeds (eq. 5)"
        };
        fit.insert("method".into(), Value::String(method.into()));
        fit.insert(
            "clocks_mhz".into(),
            Value::Array(self.clocks_mhz.iter().map(|&c| Value::Float(c)).collect()),
        );
        fit.insert(
            "files".into(),
            Value::Array(self.files.iter().cloned().map(Value::String).collect()),
        );
        if !self.scaling.is_empty() {
            let mut k = Table::new();
            let mut holds = Table::new();
            for (stage, exponent, ok) in &self.scaling {
                k.insert(
                    stage.clone(),
                    Value::Float(rounded(*exponent, FACTOR_DECIMALS)),
                );
                holds.insert(stage.clone(), Value::Boolean(*ok));
            }
            fit.insert("scaling_exponent".into(), Value::Table(k));
            fit.insert("holds_eq8".into(), Value::Table(holds));
        }
        if !self.density_by_size.is_empty() {
            let mut by_size = Table::new();
            for (size, fraction) in &self.density_by_size {
                by_size.insert(
                    size.clone(),
                    Value::Float(rounded(*fraction, DENSITY_DECIMALS)),
                );
            }
            fit.insert("valid_fraction".into(), Value::Table(by_size));
        }
        let mut root = Table::new();
        root.insert("compute".into(), Value::Table(compute));
        if let Some(density) = self.disparity_density {
            let mut camera = Table::new();
            camera.insert(
                "disparity_density".into(),
                Value::Float(rounded(density, DENSITY_DECIMALS)),
            );
            root.insert("camera".into(), Value::Table(camera));
        }
        root.insert("fit".into(), Value::Table(fit));
        if let Some(m) = &self.machine {
            let value = Value::try_from(m).map_err(|e| BenchError::Encode {
                what: "machine section",
                source: Box::new(e),
            })?;
            root.insert("machine".into(), value);
        }
        let body = toml::to_string(&root).map_err(|e| BenchError::Encode {
            what: "profile",
            source: Box::new(e),
        })?;
        let terrain_note = if self.terrain_factor.is_some() {
            "terrain_factor = (stereo + terrain) / stereo, measured (replaces eq. 18's 3)"
        } else {
            "terrain was not measured: terrain_factor is left to the robot file"
        };
        let density_note = match (self.disparity_density, &self.algorithm) {
            (Some(_), algorithm) => format!(
                "\n# camera.disparity_density = the {} matcher's valid fraction at {} (the acuity model's rho).",
                algorithm.as_deref().unwrap_or("measured"),
                self.reference_size
            ),
            (None, _) => String::new(),
        };
        let scaling_note = match self.scaling_exponent() {
            Some(k) => format!("eq. 8 with the fitted exponent k = {k} scales it to other sizes"),
            None => "eq. 8 scales it to other sizes".to_string(),
        };
        Ok(format!(
            "# Parallax compute profile, written by `parallax fit` (eq. 5: T_stereo = alpha * T_clk + beta,\n\
             # at {}; {scaling_note}). {terrain_note}.{density_note}\n\
             # Use it with: parallax design --profile THIS.toml\n\n{body}",
            self.reference_size
        ))
    }
}
