//! `parallax run`: the engine as a robot runs it. Frames stream from a source through the
//! stages on their own threads (decode → stereo → terrain and files), and the loop's own
//! response time is measured. The work is `parallax_pipeline`; this command parses flags,
//! shows progress and prints the report.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use parallax_matcher::Algorithm;
use parallax_pipeline::{run, LoopReport, RunOptions, Sequence};
use parallax_stereo::EngineConfig;
use parallax_terrain::RenderOptions;

use crate::args::matcher::MatcherArgs;
use crate::args::pose::PoseArgs;
use crate::args::preprocess::AlphaArgs;
use crate::args::terrain_map::TerrainMapArgs;

/// Arguments of `parallax run`.
///
/// `--sequence DIR`: one folder per frame (im0.png, im1.png, calib.txt; sorted by name, as
/// `parallax render --frames` writes), optional poses (DIR/poses.txt, TUM) for the frames'
/// stamps. Each frame is rectified, matched, reprojected to the ground frame and mapped;
/// with `--out DIR` its files are written to DIR/<frame>/ (disparity.pfm and the map
/// files of `parallax terrain`). As fast as possible by default (nothing dropped);
/// `--realtime` replays at the recorded pace and drops the oldest waiting frame when a
/// stage falls behind (counted). Bags (rosbag2 / MCAP) are not read yet.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  parallax render --frames 20 --step-m 0.25 --out drive/\n  parallax run --sequence drive/ --camera-height-m 1.44 --tilt-deg 15 --json loop.json\n  parallax run --sequence drive/ --camera-height-m 1.44 --tilt-deg 15 --realtime --fps 30 --out frames/\n\nWrites: --json FILE (frames_in, frames_out, dropped, stages [median_ms, max_ms], latency [median_ms, p99_ms, max_ms], fps, slowest_stage_fps) and, with --out DIR, DIR/<frame>/{disparity.pfm, map.png, goodness.pfm, elevation.pfm, count.pfm, map.json}."
)]
pub struct Args {
    /// A folder of frame folders (the layout of `parallax render --frames`).
    #[arg(long)]
    pub sequence: PathBuf,
    /// The frames' poses, TUM format, one per frame (default DIR/poses.txt when present);
    /// their stamps pace `--realtime`.
    #[arg(long)]
    pub poses: Option<PathBuf>,
    #[command(flatten)]
    pub pose: PoseArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    #[command(flatten)]
    pub rectification: AlphaArgs,
    #[command(flatten)]
    pub map: TerrainMapArgs,
    /// Replay at the recorded pace; a stage that falls behind drops the oldest waiting frame.
    #[arg(long)]
    pub realtime: bool,
    /// The frames' rate for `--realtime`, replacing the poses' stamps (default: the stamps,
    /// or 10 frames a second without poses).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Frames waiting between two stages (default 2; 1 with --realtime, so the newest frame
    /// is the next one matched).
    #[arg(long)]
    pub queue: Option<usize>,
    /// Write each frame's disparity and map files under this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the loop's measurements as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run_command(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    if args.queue == Some(0) {
        anyhow::bail!("--queue must be at least 1 (frames waiting between two stages)");
    }
    if let Some(fps) = args.fps {
        anyhow::ensure!(
            fps.is_finite() && fps > 0.0,
            "--fps must be a positive number of frames per second, got {fps}"
        );
    }
    let Some(ground) = args.pose.pose_if_both()? else {
        anyhow::bail!("run needs --camera-height-m and --tilt-deg (the cameras' mount over the ground) for its maps");
    };
    let sequence = Sequence::open(&args.sequence, args.poses.as_deref())
        .with_context(|| format!("--sequence {}", args.sequence.display()))?;
    args.map.mapper()?; // the map options, checked with their flags' names
    let options = RunOptions {
        engine: EngineConfig {
            matcher: args.matcher.params(Algorithm::Sgm),
            alpha: args.rectification.alpha,
            cloud: true,
            ground: Some(ground),
            cloud_intensity: false,
            max_range_m: None,
        },
        terrain: args.map.params(),
        render: RenderOptions {
            caption: Some(format!(
                "Parallax terrain map of one frame of {}: Parallax {} disparity",
                args.sequence.display(),
                args.matcher.params(Algorithm::Sgm).algorithm.display_name()
            )),
            ..args.map.render_options()?
        },
        disparity_sigma_px: args.map.matcher_sigma_px(),
        realtime: args.realtime,
        fps: args.fps,
        queue_capacity: args.queue.unwrap_or(if args.realtime { 1 } else { 2 }),
        out: args.out.clone(),
    };
    let terminal = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize, dropped: usize, latency_ms: f64| {
        if terminal {
            eprint!("\rframe {done}/{total}, {dropped} dropped, latency {latency_ms:.1} ms   ");
        }
    };
    let report = run(&sequence, &options, &progress)?;
    if terminal {
        eprintln!();
    }
    print_report(&report)?;
    if let Some(path) = &args.json {
        crate::out::write_file(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
        outln!("report -> {}", path.display());
    }
    if let Some(out) = &args.out {
        outln!("frames -> {}/<frame>/", out.display());
    }
    Ok(())
}

fn print_report(r: &LoopReport) -> anyhow::Result<()> {
    outln!(
        "{} frames in, {} out, {} dropped{}; {:.1} fps ({:.1} s), slowest stage allows {:.1} fps",
        r.frames_in,
        r.frames_out,
        r.dropped,
        if r.realtime { " (real time)" } else { "" },
        r.fps,
        r.wall_s,
        r.slowest_stage_fps
    );
    for s in &r.stages {
        outln!(
            "  {:<8} median {:>8.2} ms   max {:>8.2} ms",
            s.stage,
            s.median_ms,
            s.max_ms
        );
    }
    outln!(
        "  latency  median {:>8.2} ms   p99 {:>8.2} ms   max {:.2} ms (arrival to map)",
        r.latency.median_ms,
        r.latency.p99_ms,
        r.latency.max_ms
    );
    Ok(())
}
