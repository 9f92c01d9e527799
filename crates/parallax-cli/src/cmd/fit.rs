//! `parallax fit`: α and β of eq. 5 from results at two or more clock speeds, the scaling
//! exponent of eq. 8 from the sizes, the measured terrain factor, and a `[compute]` profile
//! for `parallax design --profile`.

use std::path::PathBuf;

use anyhow::{bail, Context};
use parallax_bench::{
    fit_all, table2, AlphaBetaMode, BenchReport, ClockedReport, ComputeProfile, FitReport,
    ImageSize, EQ8_TOLERANCE,
};

/// The paper's assumed terrain factor (eq. 18: terrain modelling ≈ 2x stereo).
const PAPER_TERRAIN_FACTOR: f64 = 3.0;

/// The manual page of `parallax fit --help`.
const LONG_ABOUT: &str = "\
Fit the paper's eq. 5, T = alpha * T_clk + beta (T_clk = 1000 / MHz, in ns), per size and stage by
least squares over the clock speeds of `parallax bench stereo --json` results (each file's
machine.clock_mhz, or --clock-mhz given once per file, in order), with the residuals; fit the
exponent k of T ~ pixels^k per stage by log-log least squares over the sizes (eq. 8 assumes
k = 1; it holds here when |k - 1| <= 0.15); and measure the terrain factor
(stereo + terrain) / stereo that replaces eq. 18's assumed 3. Stages: each measured one,
`stereo` (rectify + disparity + point_cloud, the paper's T_stereo) and `total` (all stages).

--profile OUT.toml writes a [compute] section (alpha_ms_per_ns, beta_ms, reference_columns,
reference_rows, terrain_factor, and with two or more sizes the fitted scaling_exponent of the
same stage) that `parallax design --profile OUT.toml` merges over a robot, and, when the
results recorded the matcher's density (`parallax bench stereo` does), [camera]
disparity_density: the valid fraction at the reference size, the acuity model's rho. [fit]
algorithm names the matcher the results measured; files of two algorithms are not fitted
together (fit each one's files, then compare with `parallax design --compare`).

With results at one clock speed only, alpha and beta cannot be fitted (an error): use
--scaling-only for the exponents and the terrain factor, or --assume-beta-zero to fold beta into
alpha (alpha = T / T_clk) so that a profile can still be written.

Examples:
  parallax fit slow.json fast.json --profile measured.toml
  parallax fit a.json b.json --clock-mhz 1200 --clock-mhz 2400 --json
  parallax fit here.json --scaling-only";

/// Arguments of `parallax fit` (see [`LONG_ABOUT`]).
#[derive(clap::Args)]
#[command(after_long_help = LONG_ABOUT)]
pub struct Args {
    /// Result files written by `parallax bench stereo --json` (one per clock speed).
    #[arg(required = true, value_name = "RESULT.json")]
    pub results: Vec<PathBuf>,
    /// Clock of each file, in order (overrides the file's `machine.clock_mhz`); give it for
    /// every file or for none.
    #[arg(long = "clock-mhz", value_name = "MHZ")]
    pub clock_mhz: Vec<f64>,
    /// Print the fit as JSON (`fits`, `scaling`, `terrain_factor`, …) instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write a `[compute]` profile (alpha_ms_per_ns, beta_ms, reference_columns,
    /// terrain_factor) that `parallax design --profile FILE` merges over a robot.
    #[arg(long, value_name = "OUT.toml")]
    pub profile: Option<PathBuf>,
    /// Size whose α, β go into the profile (default 320x240, the paper's, when measured).
    #[arg(long, value_name = "COLSxROWS")]
    pub reference_size: Option<String>,
    /// Fit only the scaling exponents and the terrain factor (one clock speed is enough).
    #[arg(long, conflicts_with = "assume_beta_zero")]
    pub scaling_only: bool,
    /// Assume β = 0 (all stereo time scales with the clock) and fit α through the origin, so
    /// that results at one clock speed still give a profile. Conservative when designing for
    /// a slower clock than measured, optimistic for a faster one.
    #[arg(long)]
    pub assume_beta_zero: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--profile", args.profile.as_deref())?;
    if !args.clock_mhz.is_empty() && args.clock_mhz.len() != args.results.len() {
        bail!(
            "--clock-mhz was given {} time(s) for {} result file(s): give it once per file, in order, or not at all",
            args.clock_mhz.len(),
            args.results.len()
        );
    }
    if args.scaling_only && args.profile.is_some() {
        bail!("--profile needs α and β, which --scaling-only does not fit");
    }
    let reference = args
        .reference_size
        .as_deref()
        .map(ImageSize::parse)
        .transpose()?;
    let mut inputs = Vec::with_capacity(args.results.len());
    for (i, path) in args.results.iter().enumerate() {
        let report = BenchReport::load(path)?;
        let clocked = ClockedReport::new(path.clone(), report, args.clock_mhz.get(i).copied())
            .context("give each file's clock with --clock-mhz (once per file, in order)")?;
        inputs.push(clocked);
    }
    let mode = if args.scaling_only {
        AlphaBetaMode::Skip
    } else if args.assume_beta_zero {
        AlphaBetaMode::AssumeBetaZero
    } else {
        AlphaBetaMode::LeastSquares
    };
    let fit = fit_all(&inputs, mode, reference).map_err(|e| {
        let clocks = parallax_bench::distinct_clocks_ns(&inputs).len();
        if clocks < 2 && mode == AlphaBetaMode::LeastSquares {
            anyhow::anyhow!(
                "{e}.\nRun with --scaling-only to get the scaling exponents and the terrain factor from these \
                 files, with --assume-beta-zero to fold beta into alpha, or give --clock-mhz per file if they \
                 were in fact measured at different clocks (see docs/bench-results.md for how to measure a \
                 second clock)"
            )
        } else {
            anyhow::Error::new(e)
        }
    })?;
    let profile_note = match &args.profile {
        Some(path) => {
            let machine = inputs.first().map(|i| i.report.machine.clone());
            let profile = ComputeProfile::from_fit(&fit, reference, machine)?;
            crate::out::write_file(path, profile.to_toml()?.as_bytes())
                .context("cannot write the profile")?;
            Some(format!(
                "profile written to {} ([compute] alpha_ms_per_ns = {:.3}, beta_ms = {:.3}, reference_columns = {}{}{})",
                path.display(),
                profile.alpha_ms_per_ns,
                profile.beta_ms,
                profile.reference_size.width,
                profile
                    .terrain_factor
                    .map_or(String::new(), |t| format!(", terrain_factor = {t:.3}")),
                profile
                    .disparity_density
                    .map_or(String::new(), |d| format!("; [camera] disparity_density = {d:.4}"))
            ))
        }
        None => None,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&fit)?);
    } else {
        let reports: Vec<&BenchReport> = inputs.iter().map(|i| &i.report).collect();
        print_human(&fit, &reports)?;
    }
    if let Some(note) = profile_note {
        eprintln!("{note}");
    }
    Ok(())
}

fn print_human(fit: &FitReport, reports: &[&BenchReport]) -> anyhow::Result<()> {
    outln!("Inputs (Table 2 layout, 100-best minimum per stage):");
    for input in &fit.inputs {
        outln!(
            "  {}: {:.1} MHz, T_clk = {:.4} ns",
            input.file,
            input.clock_mhz,
            input.clock_period_ns
        );
    }
    outln!("{}", table2::render(reports));
    if !fit.fits.is_empty() {
        if fit.beta_assumed_zero {
            outln!("Eq. 5 with beta assumed 0: alpha = T / T_clk (one clock speed measured):");
        } else {
            outln!(
                "Eq. 5, T = alpha * T_clk + beta, least squares over {} result files:",
                fit.inputs.len()
            );
        }
        outln!(
            "  {:<10} {:<12} {:>16} {:>12} {:>13}",
            "size",
            "stage",
            "alpha (ms/ns)",
            "beta (ms)",
            "residual (ms)"
        );
        for f in &fit.fits {
            outln!(
                "  {:<10} {:<12} {:>16.3} {:>12.3} {:>13.4}",
                f.size,
                f.stage,
                f.alpha_ms_per_ns,
                f.beta_ms,
                f.residual_ms
            );
        }
        outln!();
    }
    if !fit.scaling.is_empty() {
        outln!(
            "Eq. 8, T ∝ pixels^k (log-log least squares over {} sizes; eq. 8 holds when |k − 1| ≤ {EQ8_TOLERANCE}):",
            fit.scaling.first().map_or(0, |s| s.sizes)
        );
        outln!(
            "  {:<12} {:>8} {:>14} {:>10}",
            "stage",
            "k",
            "residual ln",
            "eq. 8"
        );
        for s in &fit.scaling {
            outln!(
                "  {:<12} {:>8.3} {:>14.4} {:>10}",
                s.stage,
                s.exponent,
                s.residual_ln,
                if s.holds_eq8 { "holds" } else { "fails" }
            );
        }
        outln!();
    }
    if let Some(t) = &fit.terrain_factor {
        outln!(
            "Terrain factor at {}: (stereo {:.3} ms + terrain {:.3} ms) / stereo = {:.3} (eq. 18 assumed {PAPER_TERRAIN_FACTOR})",
            t.size, t.stereo_ms, t.terrain_ms, t.factor
        );
    }
    if !fit.density.is_empty() {
        outln!(
            "Density ({} matcher, valid pixels / all pixels, mean over the files): {}",
            fit.algorithm.as_deref().unwrap_or("unknown"),
            parallax_bench::density_line(
                fit.density
                    .iter()
                    .map(|d| (d.size.as_str(), d.valid_fraction))
            )
        );
    }
    for note in &fit.notes {
        outln!("note: {note}");
    }
    Ok(())
}
