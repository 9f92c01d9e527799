//! `parallax design` and `parallax sweep`: the configuration equations of `parallax-design` on
//! the command line (human report by default, `--json` for programs, `--plot DIR` for figures).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use parallax_design::sweep::{Catalog, SweepLimits, SweepPoint, SweepSpace};
use parallax_design::{
    evaluate, evaluate_alternatives, format_comparison, format_report, load_alternatives,
    load_robot, presets, ComparedReport, Robot,
};

const DESIGN_ABOUT: &str = "\
Evaluate the paper's configuration equations (eq. 1-18) for one robot and print every
performance parameter: response time and distance (eq. 4-6, 18), maneuver coefficient (eq. 3),
minimum fields of view (eq. 9, 10), detection range (eq. 11-13) and computing power (eq. 14-16).

The robot comes from --robot FILE.toml (sections [robot], [camera], [compute]) or a built-in
--preset (default: hyperion, the paper's robot). Then each --profile FILE.toml is merged over it
(e.g. the [compute] section written by `parallax fit`; unknown sections such as [fit] or
[machine] are ignored), then each --set section.key=value (`none` removes an optional key).

A profile written by `parallax fit` from `parallax bench stereo` results also carries the
matcher's measured density ([camera] disparity_density, the fraction of pixels with a valid
disparity): the acuity model takes its rho from it (rho = 1.03 x density / 0.846, the fitted rho
scaled by the density it was fitted at), so the known range and the acuity detection range are
those of that matcher. --compare FILE.toml (repeatable) evaluates the robot once more per file,
merged after the --profile files, and prints the configurations side by side: with one profile
per matcher (`bench stereo --algorithm bm` / `--algorithm sgm`, each through `fit --profile`),
what the denser matcher costs in response distance and buys in known and detection range.

Examples:
  parallax design
  parallax design --set camera.columns=80 --set camera.rows=60 --set compute.clock_mhz=200
  parallax design --robot my_robot.toml --profile measured.toml --json
  parallax design --profile bm.toml --compare sgm.toml";

const SWEEP_ABOUT: &str = "\
Explore CPU x number of CPUs x image resolution for one robot: every CPU of --catalog, 1..=N
CPUs (--max-cpus), and each resolution (--columns; rows = 3/4 columns, eq. 7). A configuration is
feasible when it meets the field of view (eq. 9/10), the detection range (eq. 13) and the
optional --max-d-response-m and --max-power-w limits. Feasible configurations are printed by
increasing power, then the Pareto front of power against response distance.

--plot DIR writes PNG and SVG: fig6_ymax_vs_h (paper Figure 6), fig7_dresponse_vs_clock (paper
Figure 7) and power_vs_dresponse (with the Pareto front).

Example:
  parallax sweep --catalog crates/parallax-design/catalog/cpus.toml --max-power-w 20 --plot plots";

/// Where the robot comes from (shared by `design` and `sweep`).
#[derive(clap::Args, Debug)]
pub struct RobotArgs {
    /// Robot description TOML with [robot], [camera] and [compute] sections.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "preset")]
    pub robot: Option<PathBuf>,
    /// Built-in robot, used when --robot is not given.
    #[arg(long, value_name = "NAME", default_value = "hyperion",
          value_parser = clap::builder::PossibleValuesParser::new(presets::NAMES))]
    pub preset: String,
    /// Merge a TOML profile over the robot (repeatable, in order), e.g. `parallax fit --profile`.
    #[arg(long, value_name = "FILE.toml")]
    pub profile: Vec<PathBuf>,
    /// Override one key, e.g. camera.columns=80 (repeatable; applied last).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

impl RobotArgs {
    fn load(&self) -> anyhow::Result<Robot> {
        let profiles: Vec<&Path> = self.profile.iter().map(PathBuf::as_path).collect();
        let sets: Vec<&str> = self.set.iter().map(String::as_str).collect();
        let (robot, warnings) = load_robot(self.robot.as_deref(), &self.preset, &profiles, &sets)?;
        for warning in warnings {
            eprintln!("warning: {warning}");
        }
        Ok(robot)
    }
}

/// Arguments of `parallax design`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = DESIGN_ABOUT)]
pub struct DesignArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Print one JSON object (the keys of the report, plus `robot`: the merged input, and
    /// with --compare `compare`: one report per configuration).
    #[arg(long)]
    pub json: bool,
    /// Also evaluate the robot with this profile merged after the --profile files (repeatable),
    /// and print the configurations side by side (e.g. one `parallax fit` profile per matcher).
    #[arg(long, value_name = "FILE.toml")]
    pub compare: Vec<PathBuf>,
}

/// Arguments of `parallax sweep`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = SWEEP_ABOUT)]
pub struct SweepArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// CPU catalog TOML ([[cpu]] entries), e.g. crates/parallax-design/catalog/cpus.toml.
    #[arg(long, value_name = "CPUS.toml")]
    pub catalog: PathBuf,
    /// Largest acceptable response distance D_response (m).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub max_d_response_m: Option<f64>,
    /// Largest acceptable computing power (W).
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub max_power_w: Option<f64>,
    /// Sweep 1..=N CPUs.
    #[arg(long, value_name = "N", default_value_t = parallax_design::sweep::DEFAULT_MAX_CPUS)]
    pub max_cpus: u32,
    /// Image widths to sweep (rows = 3/4 of each).
    #[arg(long, value_name = "COLS", value_delimiter = ',', default_values_t = parallax_design::sweep::DEFAULT_COLUMNS)]
    pub columns: Vec<u32>,
    /// Print only the N best feasible configurations (0 = all).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub top: usize,
    /// Print one JSON object: limits, configurations, feasible_count, pareto_front.
    #[arg(long)]
    pub json: bool,
    /// Write Figure 6, Figure 7 and power vs D_response (PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `parallax design`.
pub fn run_design(args: DesignArgs) -> anyhow::Result<()> {
    let (robot, compared) = if args.compare.is_empty() {
        (args.robot.load()?, None)
    } else {
        let r = &args.robot;
        let profiles: Vec<&Path> = r.profile.iter().map(PathBuf::as_path).collect();
        let compare: Vec<&Path> = args.compare.iter().map(PathBuf::as_path).collect();
        let sets: Vec<&str> = r.set.iter().map(String::as_str).collect();
        let (alternatives, warnings) =
            load_alternatives(r.robot.as_deref(), &r.preset, &profiles, &compare, &sets)?;
        for warning in warnings {
            eprintln!("warning: {warning}");
        }
        let compared = evaluate_alternatives(&alternatives);
        let Some(first) = alternatives.into_iter().next() else {
            bail!("no configuration to compare");
        };
        (first.robot, Some(compared))
    };
    let report = evaluate(&robot);
    if args.json {
        #[derive(serde::Serialize)]
        struct Output<'a> {
            #[serde(flatten)]
            report: &'a parallax_design::DesignReport,
            robot: &'a Robot,
            #[serde(skip_serializing_if = "Option::is_none")]
            compare: Option<&'a [ComparedReport]>,
        }
        let output = Output {
            report: &report,
            robot: &robot,
            compare: compared.as_deref(),
        };
        emit(&format!("{}\n", serde_json::to_string_pretty(&output)?))
    } else {
        let mut text = format_report(&robot, &report);
        if let Some(compared) = &compared {
            text.push('\n');
            text.push_str(&format_comparison(compared));
        }
        emit(&text)
    }
}

/// Writes to stdout; a closed pipe (`parallax design | head`) ends quietly.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn positive(flag: &str, value: Option<f64>) -> anyhow::Result<()> {
    match value {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            bail!("{flag} = {x}: allowed 0 < {flag} (a finite number)")
        }
        _ => Ok(()),
    }
}

/// `parallax sweep`.
pub fn run_sweep(args: SweepArgs) -> anyhow::Result<()> {
    positive("--max-d-response-m", args.max_d_response_m)?;
    positive("--max-power-w", args.max_power_w)?;
    if args.max_cpus == 0 {
        bail!("--max-cpus = 0: allowed 1 <= --max-cpus");
    }
    if let Some(bad) = args.columns.iter().find(|c| **c == 0) {
        bail!("--columns contains {bad}: every width must be a positive integer");
    }
    let robot = args.robot.load()?;
    let catalog = Catalog::from_file(&args.catalog)?;
    let limits = SweepLimits {
        max_d_response_m: args.max_d_response_m,
        max_power_w: args.max_power_w,
    };
    let space = SweepSpace {
        columns: args.columns.clone(),
        max_cpus: args.max_cpus,
    };
    // The space is checked here so that its error can name the flags.
    space.validate(catalog.cpus.len()).with_context(|| {
        format!(
            "--columns ({} widths) x --max-cpus {}",
            args.columns.len(),
            args.max_cpus
        )
    })?;
    let result = parallax_design::sweep::sweep(
        &robot,
        &catalog,
        &args.catalog.display().to_string(),
        &space,
        &limits,
    )?;
    if args.json {
        emit(&format!("{}\n", serde_json::to_string_pretty(&result)?))?;
    } else {
        emit(&format_sweep(&result, args.top))?;
    }
    if let Some(dir) = &args.plot {
        let files = parallax_lab::design_plots::write_plots(&robot, Some(&result), dir)
            .with_context(|| format!("writing plots into {}", dir.display()))?;
        for file in files {
            eprintln!("wrote {}", file.display());
        }
    }
    Ok(())
}

fn header() -> String {
    format!(
        "{:<48} {:>6} {:>2} {:>8} {:>9} {:>9} {:>8} {:>6}",
        "CPU", "MHz", "N", "image", "T_resp ms", "D_resp cm", "power W", "y_max"
    )
}

fn row(p: &SweepPoint) -> String {
    format!(
        "{:<48} {:>6.0} {:>2} {:>8} {:>9.1} {:>9.2} {:>8.1} {:>6.2}",
        if p.assumed {
            format!("{} *", p.cpu)
        } else {
            p.cpu.clone()
        },
        p.clock_mhz,
        p.cpus,
        format!("{}x{}", p.columns, p.rows),
        p.t_response_ms,
        p.d_response_m * 100.0,
        p.power_w,
        p.y_max_m
    )
}

fn format_sweep(result: &parallax_design::sweep::SweepResult, top: usize) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let total = result.configurations.len();
    let _ = writeln!(out,
        "{} of {} configurations feasible (eq. 9/10 field of view, eq. 13 y_max >= {:.2} m{}{}), by power:",
        result.feasible_count,
        total,
        result.y_max_required_m,
        result
            .limits
            .max_d_response_m
            .map_or(String::new(), |x| format!(", D_response <= {x} m")),
        result
            .limits
            .max_power_w
            .map_or(String::new(), |p| format!(", power <= {p} W")),
    );
    let _ = writeln!(out, "{}", header());
    let shown = if top == 0 {
        result.feasible_count
    } else {
        top.min(result.feasible_count)
    };
    for p in result.configurations.iter().take(shown) {
        let _ = writeln!(out, "{}", row(p));
    }
    if shown < result.feasible_count {
        let _ = writeln!(
            out,
            "... {} more (--top 0 shows all)",
            result.feasible_count - shown
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "Pareto front (lower power, shorter D_response, longer y_max):"
    );
    let _ = writeln!(out, "{}", header());
    for p in &result.pareto_front {
        let _ = writeln!(out, "{}", row(p));
    }
    if result.configurations.iter().any(|p| p.assumed) {
        let _ = writeln!(
            out,
            "* alpha and beta assumed, not measured (see the catalog's header): measure them with `parallax bench stereo` + `parallax fit --profile`"
        );
    }
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for p in result.configurations.iter().filter(|p| !p.feasible) {
        for why in &p.rejected_because {
            let kind = why.split(' ').next().unwrap_or_default().to_string();
            *reasons.entry(kind).or_default() += 1;
        }
    }
    if !reasons.is_empty() {
        let _ = writeln!(out);
        let list: Vec<String> = reasons.iter().map(|(k, n)| format!("{k}: {n}")).collect();
        let _ = writeln!(
            out,
            "{} infeasible; broken constraints: {}",
            total - result.feasible_count,
            list.join(", ")
        );
    }
    out
}
