//! `parallax bench stereo`: the paper's stereo benchmark (Section 5.1, Table 2). The loop is
//! `parallax_lab::stereo_bench`; this module parses flags, shows progress and prints.

use parallax_matcher::Algorithm;
use std::path::PathBuf;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use parallax_bench::{table2, BenchReport, SizeSpec};
use parallax_lab::stereo_bench::{benchmark, BenchInput, BUILTIN_SIZES, DEFAULT_POSE};

use crate::args::matcher::MatcherArgs;
use crate::args::pair::OptionalPairArgs;
use crate::args::pose::PoseArgs;

/// The manual page of `parallax bench stereo --help`.
const LONG_ABOUT: &str = "\
Time each stage of the stereo engine -- rectify (the paper's preProcessImages), disparity
(generateDisparity), point_cloud (generatePtCloud) -- and the terrain mapper, --runs times per
size, and keep the minimum (\"100-best\": noise only ever adds time), with the median and the
maximum, in ms and CPU cycles (rdtsc on x86_64, as the engine's instrumentation counts them).
The table has the layout of the paper's Table 2. One untimed warm-up frame per size first builds
the remap tables and buffers.

Without --left/--right it uses the built-in synthetic rock field, rendered at 640x480; its
calibration is given to the engine as a raw pinhole pair, so rectify does the full remap a real
camera needs. Every size is made by decimation (box average, by powers of two) from the input,
as the paper made 160x120 and 80x60 from 320x240. All matcher options of `parallax disparity`
apply, so a run can match a peer's settings.

With --left/--right and no --calib the pair is taken as rectified with unknown geometry: no
point cloud and no terrain map are computed, so only rectify (a copy) and disparity are timed.
--camera-height-m and --tilt-deg give the pose of an image pair for the ground-frame cloud and
the terrain map (default 1.44 m, Hyperion's camera, and 25 deg; the built-in scene knows its
own).

After the table: the matcher's density per size (the fraction of pixels with a valid disparity,
the acuity model's rho), which `parallax fit --profile` carries into the profile as
camera.disparity_density for `parallax design`.

--json OUT writes machine, runs, threads, results, algorithm and density for `parallax fit`.

Examples:
  parallax bench stereo --runs 100 --json here.json
  parallax bench stereo --left im0.png --right im1.png --calib calib.txt --sizes native
  parallax bench stereo --num-disparities 32 --window 7 --threads 2";

/// Arguments of `parallax bench stereo` (see [`LONG_ABOUT`]).
#[derive(clap::Args)]
#[command(after_long_help = LONG_ABOUT)]
pub struct Args {
    // An image pair (see LONG_ABOUT); without it the built-in rock-field scene.
    #[command(flatten)]
    pub pair: OptionalPairArgs,
    /// Sizes to benchmark, comma-separated COLUMNSxROWS, /FACTOR (a power of two) or
    /// `native` (the input's own size). Each must be the input's size divided by a power of
    /// two. Default: 640x480,320x240,
    /// 160x120,80x60 for the built-in scene, `native` with images.
    #[arg(long, value_name = "SIZES")]
    pub sizes: Option<String>,
    /// Timed runs per size (the paper: 100); the minimum is the result.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Write the results as JSON (machine, runs, threads, results) for `parallax fit`.
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    // The pose of an image pair (see LONG_ABOUT for the defaults).
    #[command(flatten)]
    pub pose: PoseArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    if args.runs == 0 {
        bail!("--runs must be at least 1 (the paper used 100)");
    }
    let pose = args.pose.pose_or(DEFAULT_POSE)?;
    let files = args.pair.files();
    let default_sizes = if files.is_none() {
        BUILTIN_SIZES
    } else {
        "native"
    };
    let specs =
        SizeSpec::parse_list(args.sizes.as_deref().unwrap_or(default_sizes)).context("--sizes")?;
    if specs.is_empty() {
        bail!("--sizes is empty: give e.g. 320x240 or native");
    }
    let input = match &files {
        None => BenchInput::builtin(&specs)?,
        Some(f) => BenchInput::files(&f.left, &f.right, f.calibration()?.as_ref(), pose)?,
    };
    let sizes = input.sizes(&specs)?;
    let params = args.matcher.params(Algorithm::Bm);
    let progress = progress_bar((sizes.len() * args.runs) as u64);
    let mut current = None;
    let report = benchmark(&input, &sizes, &params, args.runs, |size| {
        if current != Some(size) {
            progress.set_message(size.to_string());
            current = Some(size);
        }
        progress.inc(1);
    })?;
    progress.finish_and_clear();
    print_report(&report)?;
    if let Some(path) = &args.json {
        report.save(path)?;
        eprintln!("results written to {}", path.display());
    }
    Ok(())
}

fn progress_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "bench {msg:>8} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn print_report(report: &BenchReport) -> anyhow::Result<()> {
    let m = &report.machine;
    outln!(
        "Stereo benchmark (paper Table 2 layout): 100-best = minimum of {} runs per stage; {} matcher thread(s)",
        report.runs, report.threads
    );
    outln!(
        "{} | {} logical cores | clock {} ({}) | {} | Parallax {}{}",
        m.cpu_model,
        m.logical_cores,
        m.clock_mhz
            .map_or("unknown".to_string(), |c| format!("{c:.0} MHz")),
        m.clock_source,
        m.os,
        m.parallax_version,
        m.git_commit
            .as_deref()
            .map_or(String::new(), |c| format!(" ({c})"))
    );
    if let Some(tsc) = m.tsc_mhz {
        outln!("cycles are time-stamp-counter ticks at {tsc:.0} MHz");
    }
    outln!();
    out!("{}", table2::render(&[report]));
    if !report.density.is_empty() {
        outln!(
            "density ({} matcher, valid pixels / all pixels): {}",
            report.algorithm.as_deref().unwrap_or("unknown"),
            parallax_bench::density_line(
                report
                    .density
                    .iter()
                    .map(|d| (d.size.as_str(), d.valid_fraction))
            )
        );
    }
    Ok(())
}
