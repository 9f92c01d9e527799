//! `parallax bench stereo`: the paper's stereo benchmark (Section 5.1, Table 2). Each stage
//! of the instrumented engine (`rectify`, `disparity`, `point_cloud`) and the terrain mapper
//! is run `--runs` times per size; the minimum ("100-best"), median and maximum are kept, in
//! ms and CPU cycles, as the engine's own instrumentation measured them.

use std::path::PathBuf;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use parallax_bench::{
    table2, BenchReport, Harness, ImageSize, MachineInfo, SizeSpec, StageSample, STAGE_TERRAIN,
};
use parallax_image::decimate_gray;
use parallax_stereo::instrument::time_stage;
use parallax_stereo::{
    load_calibration, EngineConfig, GroundPose, StereoCalibration, StereoEngine, StereoPair,
};
use parallax_terrain::{TerrainMapper, TerrainParams};

use crate::cmd::matcher_args::MatcherArgs;

/// The sizes benchmarked on the built-in scene (the paper's 320x240 and its decimations,
/// plus 640x480).
const BUILTIN_SIZES: &str = "640x480,320x240,160x120,80x60";
/// The built-in scene is rendered at this size (or at the largest requested, if larger).
const BUILTIN_RENDER_SIZE: ImageSize = ImageSize {
    columns: 640,
    rows: 480,
};
/// The decimation steps the image and calibration code support.
const DECIMATION_STEPS: [usize; 2] = [4, 2];
/// Hyperion's camera pose (SPEC: H = 1.44 m) and the built-in scene's pitch, used for the
/// ground-frame cloud of image pairs when none is given.
const DEFAULT_CAMERA_HEIGHT_M: f64 = parallax_scene::HYPERION_CAMERA_HEIGHT_M;
const DEFAULT_TILT_DEG: f64 = parallax_scene::DEFAULT_TILT_DEG;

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

--json OUT writes machine, runs, threads and results for `parallax fit`.

Examples:
  parallax bench stereo --runs 100 --json here.json
  parallax bench stereo --left im0.png --right im1.png --calib calib.txt --sizes native
  parallax bench stereo --num-disparities 32 --window 7 --threads 2";

/// Arguments of `parallax bench stereo` (see [`LONG_ABOUT`]).
#[derive(clap::Args)]
#[command(after_long_help = LONG_ABOUT)]
pub struct Args {
    /// Left image (with --right). Without images the built-in rock-field scene is used.
    #[arg(long, requires = "right", value_name = "L")]
    pub left: Option<PathBuf>,
    /// Right image (with --left).
    #[arg(long, requires = "left", value_name = "R")]
    pub right: Option<PathBuf>,
    /// Calibration of the pair (one stereo file, or LEFT,RIGHT ROS camera_info files).
    /// Without it the pair is taken as rectified with unknown geometry: no point cloud and
    /// no terrain map are computed, so only rectify (a copy) and disparity are timed.
    #[arg(
        long,
        requires = "left",
        value_name = "FILE[,FILE]",
        value_delimiter = ','
    )]
    pub calib: Vec<PathBuf>,
    /// Sizes to benchmark, comma-separated COLUMNSxROWS or `native` (the input's own size).
    /// Each must be the input's size divided by a power of two. Default: 640x480,320x240,
    /// 160x120,80x60 for the built-in scene, `native` with images.
    #[arg(long, value_name = "SIZES")]
    pub sizes: Option<String>,
    /// Timed runs per size (the paper: 100); the minimum is the result.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Write the results as JSON (machine, runs, threads, results) for `parallax fit`.
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    /// Height of the left camera over the ground, for the ground-frame cloud and the terrain
    /// map of an image pair (the built-in scene knows its own).
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT_M, value_name = "M")]
    pub camera_height_m: f64,
    /// Downward pitch of the cameras, degrees, for an image pair (the built-in scene knows its own).
    #[arg(long, default_value_t = DEFAULT_TILT_DEG, value_name = "DEG")]
    pub tilt_deg: f64,
    #[command(flatten)]
    pub matcher: MatcherArgs,
}

/// The full-size input: the pair, what it is, and its ground pose.
struct Input {
    pair: StereoPair,
    description: String,
    pose: GroundPose,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    super::out::prepare_optional_output("--json", args.json.as_deref())?;
    if args.runs == 0 {
        bail!("--runs must be at least 1 (the paper used 100)");
    }
    if !(args.camera_height_m.is_finite() && args.camera_height_m > 0.0) {
        bail!(
            "--camera-height-m must be a positive number of metres, got {}",
            args.camera_height_m
        );
    }
    if !(args.tilt_deg.is_finite() && args.tilt_deg > -90.0 && args.tilt_deg < 90.0) {
        bail!(
            "--tilt-deg must be in (-90, 90) degrees, got {}",
            args.tilt_deg
        );
    }
    let builtin = args.left.is_none();
    let specs = SizeSpec::parse_list(args.sizes.as_deref().unwrap_or(if builtin {
        BUILTIN_SIZES
    } else {
        "native"
    }))
    .context("--sizes")?;
    if specs.is_empty() {
        bail!("--sizes is empty: give e.g. 320x240 or native");
    }
    let input = if builtin {
        builtin_input(&specs)?
    } else {
        file_input(&args)?
    };
    let native = ImageSize::new(input.pair.left.width(), input.pair.left.height());
    let mut sizes: Vec<(ImageSize, usize)> = Vec::new();
    for spec in &specs {
        let size = match spec {
            SizeSpec::Native => native,
            SizeSpec::Fixed(s) => *s,
        };
        let factor = native.decimation_factor_to(size).with_context(|| {
            format!(
                "size {size} cannot be made from the {native} input ({}) by decimating by a power of two",
                input.description
            )
        })?;
        if !sizes.iter().any(|(s, _)| *s == size) {
            sizes.push((size, factor));
        }
    }

    let params = args.matcher.params();
    let threads = if params.threads == 0 {
        rayon::current_num_threads()
    } else {
        params.threads
    };
    let machine = MachineInfo::detect();
    let progress = progress_bar((sizes.len() * args.runs) as u64);
    let mut harness = Harness::new();
    for &(size, factor) in &sizes {
        progress.set_message(size.to_string());
        let pair = decimate_pair(&input.pair, factor)
            .with_context(|| format!("cannot decimate {} to {size}", input.description))?;
        let config = EngineConfig {
            matcher: params.clone(),
            ground: Some(input.pose),
            cloud_intensity: false,
            ..EngineConfig::default()
        };
        let mut engine = StereoEngine::new(config).context("matcher options")?;
        engine
            .check_disparity_range(size.columns)
            .with_context(|| format!("at {size}"))?;
        let mut mapper = TerrainMapper::new(TerrainParams::default()).context("terrain map")?;
        // Untimed warm-up: builds the remap tables and the matcher's buffers.
        run_once(&mut engine, &mut mapper, &pair, size, None)?;
        for _ in 0..args.runs {
            run_once(&mut engine, &mut mapper, &pair, size, Some(&mut harness))?;
            progress.inc(1);
        }
    }
    progress.finish_and_clear();

    let report = BenchReport {
        machine,
        runs: args.runs,
        threads,
        input: Some(serde_json::json!({
            "source": input.description,
            "native_size": native.to_string(),
            "matcher": params,
            "ground_pose": input.pose,
            "terrain": TerrainParams::default(),
            "decimation": "box average by powers of two from the native size",
        })),
        results: harness.results(),
    };
    print_report(&report)?;
    if let Some(path) = &args.json {
        report.save(path)?;
        eprintln!("results written to {}", path.display());
    }
    Ok(())
}

/// One frame through the engine and the mapper; records the timings when given a harness.
pub(crate) fn run_once(
    engine: &mut StereoEngine,
    mapper: &mut TerrainMapper,
    pair: &StereoPair,
    size: ImageSize,
    harness: Option<&mut Harness>,
) -> anyhow::Result<()> {
    let frame = engine
        .process(pair)
        .with_context(|| format!("stereo engine at {size}"))?;
    let mut timings = frame.timings;
    if let Some(cloud) = &frame.cloud {
        let (classes, timing) =
            time_stage(STAGE_TERRAIN, || mapper.map(&cloud.points).class_counts());
        std::hint::black_box(classes);
        timings.push(timing);
    }
    if let Some(harness) = harness {
        for t in &timings {
            harness.record(
                size,
                &t.stage,
                StageSample {
                    ms: t.wall_ms(),
                    cycles: t.cycles,
                },
            );
        }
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
    Ok(())
}

/// The built-in rock field, rendered at 640x480 (or the largest requested size, if larger).
fn builtin_input(specs: &[SizeSpec]) -> anyhow::Result<Input> {
    let render = specs
        .iter()
        .filter_map(|s| match s {
            SizeSpec::Fixed(size) => Some(*size),
            SizeSpec::Native => None,
        })
        .filter(|s| s.columns > BUILTIN_RENDER_SIZE.columns || s.rows > BUILTIN_RENDER_SIZE.rows)
        .max_by_key(|s| s.pixels())
        .unwrap_or(BUILTIN_RENDER_SIZE);
    let scene = parallax_scene::builtin_scene(render.columns, render.rows)
        .with_context(|| format!("cannot render the built-in scene at {render}"))?;
    let c = &scene.calib;
    let geometry = c.rectified_geometry();
    let mut calibration = StereoCalibration::from_geometry(&geometry, "built-in scene");
    // Given as a raw pinhole pair, so `rectify` computes and applies the remap tables.
    calibration.rectified = false;
    let pose = GroundPose {
        camera_height_m: c.camera_height_m.unwrap_or(DEFAULT_CAMERA_HEIGHT_M),
        tilt_deg: c.tilt_deg.unwrap_or(DEFAULT_TILT_DEG),
    };
    Ok(Input {
        pair: StereoPair {
            name: scene.name.clone(),
            left: scene.left,
            right: scene.right,
            calibration: Some(calibration),
            left_path: None,
            right_path: None,
        },
        description: format!(
            "built-in rock-field scene ({render}, seed {})",
            parallax_scene::builtin_params(render.columns, render.rows).seed
        ),
        pose,
    })
}

fn file_input(args: &Args) -> anyhow::Result<Input> {
    let (Some(left), Some(right)) = (&args.left, &args.right) else {
        bail!("--left and --right go together");
    };
    let calibration = if args.calib.is_empty() {
        None
    } else {
        Some(load_calibration(&args.calib)?)
    };
    let pair = parallax_stereo::source::load_pair(left, right, calibration.as_ref(), 1)?;
    Ok(Input {
        description: format!("{} + {}", left.display(), right.display()),
        pair,
        pose: GroundPose {
            camera_height_m: args.camera_height_m,
            tilt_deg: args.tilt_deg,
        },
    })
}

/// Decimates the pair and its calibration by a power of two, in steps the image and
/// calibration code support.
fn decimate_pair(pair: &StereoPair, factor: usize) -> anyhow::Result<StereoPair> {
    let mut out = pair.clone();
    let mut left_to_do = factor;
    while left_to_do > 1 {
        let step = DECIMATION_STEPS
            .iter()
            .copied()
            .find(|s| left_to_do.is_multiple_of(*s))
            .with_context(|| format!("decimation factor {factor} is not a power of two"))?;
        out.left = decimate_gray(&out.left, step)?;
        out.right = decimate_gray(&out.right, step)?;
        out.calibration = out.calibration.map(|c| c.scaled(step)).transpose()?;
        left_to_do /= step;
    }
    Ok(out)
}
