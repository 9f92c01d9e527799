//! `parallax run`: the engine as a robot runs it. Frames stream from a source through the
//! stages on their own threads (decode → stereo → terrain and files), and the loop's own
//! response time is measured. The work is `parallax_pipeline`; this command parses flags,
//! shows progress and prints the report.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use parallax_matcher::Algorithm;
use parallax_pipeline::{
    run_source, BagOutput, BagSource, BagSourceOptions, FrameSource, LoopReport, RunOptions,
    Sequence, SequenceSource,
};
use parallax_stereo::EngineConfig;
use parallax_terrain::RenderOptions;

use crate::args::matcher::MatcherArgs;
use crate::args::pose::PoseArgs;
use crate::args::preprocess::AlphaArgs;
use crate::args::terrain_map::TerrainMapArgs;
use crate::args::topics::TopicArgs;

/// Arguments of `parallax run`.
///
/// `--sequence DIR`: one folder per frame (im0.png, im1.png, calib.txt; sorted by name, as
/// `parallax render --frames` writes), optional poses (DIR/poses.txt, TUM) for the frames'
/// stamps. Each frame is rectified, matched, reprojected to the ground frame and mapped;
/// with `--out DIR` its files are written to DIR/<frame>/ (disparity.pfm and the map
/// files of `parallax terrain`). As fast as possible by default (nothing dropped);
/// `--realtime` replays at the recorded pace and drops the oldest waiting frame when a
/// stage falls behind (counted).
///
/// `--bag PATH`: a rosbag2 bag (a folder with metadata.yaml and MCAP files, or one .mcap
/// file) with the left and right images (sensor_msgs/msg/Image mono8, mono16, rgb8, bgr8,
/// rgba8, bgra8, or CompressedImage png / jpeg) and their CameraInfo (plumb_bob,
/// rational_polynomial, equidistant; `--rectified` for rectified topics, only P used),
/// paired by header stamp. Input that cannot make a frame (an unknown encoding, an
/// unpaired image, left and right of different sizes, a CameraInfo for another size) is
/// skipped and counted (`skipped`, `skip_reasons` in the report); a corrupt or truncated
/// bag stops the run with an error after the frames before it, which are kept.
/// `--out-bag DIR` writes a rosbag2 bag (MCAP) of NS/disparity (stereo_msgs/DisparityImage),
/// NS/points2 (sensor_msgs/PointCloud2, the left optical frame) and /terrain/grid
/// (nav_msgs/OccupancyGrid), stamped like the input left image, and, with poses
/// (`--odom-topic`, or a sequence's poses), /terrain/map: the fused map
/// (frame parallax_map, the first frame's ground frame; frames' maps are in parallax_ground,
/// both with REP-103 axes, x forward, y left).
#[derive(clap::Args)]
#[command(
    group(clap::ArgGroup::new("input").required(true).args(["sequence", "bag"])),
    // a bag's flags with --sequence are an error naming the flag (`requires = "bag"` is not
    // checked by clap here: a required argument that conflicts with one given, as --bag
    // with --sequence, counts as satisfied)
    mut_arg("left_topic", |a| a.conflicts_with("sequence")),
    mut_arg("right_topic", |a| a.conflicts_with("sequence")),
    mut_arg("left_info_topic", |a| a.conflicts_with("sequence")),
    mut_arg("right_info_topic", |a| a.conflicts_with("sequence")),
    after_help = "Examples:\n  parallax render --frames 20 --step-m 0.25 --out drive/\n  parallax run --sequence drive/ --camera-height-m 1.44 --tilt-deg 15 --json loop.json\n  parallax run --sequence drive/ --camera-height-m 1.44 --tilt-deg 15 --realtime --fps 30 --out frames/\n  parallax run --bag drive_bag/ --namespace /stereo --camera-height-m 1.44 --tilt-deg 15 --out-bag result_bag/\n  parallax run --bag drive_bag/ --odom-topic /odom --sync-tolerance-ms 5 --camera-height-m 1.44 --tilt-deg 15 --out-bag result_bag/\n\nWrites: --json FILE (frames_in, frames_out, dropped, stages [median_ms, max_ms], latency [median_ms, p99_ms, max_ms], fps, slowest_stage_fps, skipped, skip_reasons, source_error, out_bag, and with --robot/--preset response [measured_t_response_ms, predicted_t_response_ms, measured_d_response_m, predicted_d_response_m, measured_over_predicted]), with --out DIR, DIR/<frame>/{disparity.pfm, map.png, goodness.pfm, elevation.pfm, count.pfm, map.json}, and with --out-bag DIR a rosbag2 folder (metadata.yaml, DIR_0.mcap)."
)]
pub struct Args {
    /// A folder of frame folders (the layout of `parallax render --frames`).
    #[arg(long)]
    pub sequence: Option<PathBuf>,
    /// A rosbag2 bag: a folder with metadata.yaml (MCAP storage) or one .mcap file.
    #[arg(long, conflicts_with_all = ["sequence", "poses"])]
    pub bag: Option<PathBuf>,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// The bag's images are rectified: use only the CameraInfos' P (no remap).
    #[arg(long, conflicts_with = "sequence")]
    pub rectified: bool,
    /// The robot's odometry (nav_msgs/msg/Odometry) in the bag: each frame takes the pose
    /// nearest its stamp (within 100 ms; a frame without one is skipped and counted), and
    /// --out-bag gains /terrain/map, the fused map in the first frame's ground frame.
    #[arg(long, conflicts_with = "sequence")]
    pub odom_topic: Option<String>,
    /// Pair left and right images whose stamps differ by at most this, ms (default 0: equal
    /// stamps only).
    #[arg(long, default_value_t = 0.0, conflicts_with = "sequence")]
    pub sync_tolerance_ms: f64,
    /// Write the frames' disparity, cloud and map as ROS 2 messages into this rosbag2
    /// folder (MCAP; written under a temporary name and renamed when complete).
    #[arg(long)]
    pub out_bag: Option<PathBuf>,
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
    /// or 10 frames a second without poses); a sequence's only (a bag has its stamps).
    #[arg(long, conflicts_with = "bag")]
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
    /// Compare the loop's measured response (median latency from a frame's arrival to its
    /// map) with eq. 4 / eq. 18 of this robot (TOML as `parallax design --robot`): the
    /// report gains `response` (measured and predicted T_response and D_response).
    #[arg(long, value_name = "FILE.toml", conflicts_with = "preset")]
    pub robot: Option<PathBuf>,
    /// A built-in robot for the same comparison (as `parallax design --preset`).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(parallax_design::presets::NAMES))]
    pub preset: Option<String>,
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
    anyhow::ensure!(
        args.sync_tolerance_ms.is_finite() && args.sync_tolerance_ms >= 0.0,
        "--sync-tolerance-ms must be a number of milliseconds >= 0, got {}",
        args.sync_tolerance_ms
    );
    // --namespace names a bag's topics and --out-bag's; a sequence with no --out-bag has
    // none (the default is not told from the same value given)
    anyhow::ensure!(
        args.sequence.is_none()
            || args.out_bag.is_some()
            || args.topics.namespace == crate::args::topics::DEFAULT_NAMESPACE,
        "--namespace {} with --sequence names only --out-bag's topics: give --out-bag, or leave --namespace out",
        args.topics.namespace
    );
    let topics = args.topics.topics(|raw| raw)?;
    args.map.mapper()?; // the map options, checked with their flags' names
    let sequence;
    let mut source: Box<dyn FrameSource> = match (&args.sequence, &args.bag) {
        (Some(dir), _) => {
            sequence = Sequence::open(dir, args.poses.as_deref())
                .with_context(|| format!("--sequence {}", dir.display()))?;
            Box::new(SequenceSource::new(&sequence, args.fps))
        }
        (None, Some(bag)) => {
            let options = BagSourceOptions {
                topics,
                sync_tolerance_ns: (args.sync_tolerance_ms * 1e6).round() as u64,
                rectified: args.rectified,
                odom_topic: args.odom_topic.clone(),
            };
            Box::new(
                BagSource::open(bag, options)
                    .with_context(|| format!("--bag {}", bag.display()))?,
            )
        }
        (None, None) => anyhow::bail!("run needs --sequence DIR or --bag PATH"),
    };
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
        fusion: args.map.fusion_params(),
        render: RenderOptions {
            caption: Some(format!(
                "Parallax terrain map of one frame of {}: Parallax {} disparity",
                args.sequence
                    .as_ref()
                    .or(args.bag.as_ref())
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
                args.matcher.params(Algorithm::Sgm).algorithm.display_name()
            )),
            ..args.map.render_options()?
        },
        disparity_sigma_px: args.map.matcher_sigma_px(),
        realtime: args.realtime,
        fps: args.fps,
        queue_capacity: args.queue.unwrap_or(if args.realtime { 1 } else { 2 }),
        out: args.out.clone(),
        out_bag: args.out_bag.as_ref().map(|path| BagOutput {
            path: path.clone(),
            namespace: args.topics.namespace.clone(),
        }),
    };
    let terminal = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize, dropped: usize, latency_ms: f64| {
        if terminal {
            eprint!("\rframe {done}/{total}, {dropped} dropped, latency {latency_ms:.1} ms   ");
        }
    };
    let report = run_source(source.as_mut(), &options, &progress)?;
    if terminal {
        eprintln!();
    }
    print_report(&report)?;
    let response = response_comparison(&args, &report)?;
    if let Some(r) = &response {
        print_response(r)?;
    }
    if let Some(path) = &args.json {
        let mut json = serde_json::to_value(&report)?;
        if let (Some(r), Some(map)) = (&response, json.as_object_mut()) {
            map.insert("response".into(), serde_json::to_value(r)?);
        }
        crate::out::write_file(path, serde_json::to_string_pretty(&json)?.as_bytes())?;
        outln!("report -> {}", path.display());
    }
    if let Some(out) = &args.out {
        outln!("frames -> {}/<frame>/", out.display());
    }
    if let (Some(path), Some(counts)) = (&args.out_bag, &report.out_bag) {
        let listed: Vec<String> = counts.iter().map(|(t, n)| format!("{t} {n}")).collect();
        outln!("bag -> {} ({})", path.display(), listed.join(", "));
    }
    if let Some(e) = &report.source_error {
        anyhow::bail!(
            "{e} (the {} frames before it were processed and written)",
            report.frames_out
        );
    }
    Ok(())
}

/// The loop's response against the paper's prediction for one robot (`response` in the
/// JSON report).
#[derive(serde::Serialize)]
struct ResponseComparison {
    robot: String,
    velocity_m_s: f64,
    /// The measured response: median and p99 latency from arrival to map, ms, and the
    /// distance travelled in the median (eq. 6 with the measured time), m.
    measured_t_response_ms: f64,
    measured_t_response_p99_ms: f64,
    measured_d_response_m: f64,
    /// eq. 4 (stereo on the robot's CPUs, with its network time) and eq. 18 (× terrain
    /// factor), ms; eq. 6's D_response from eq. 18, m.
    predicted_t_response_stereo_ms: f64,
    predicted_t_response_ms: f64,
    predicted_d_response_m: f64,
    /// measured / predicted (eq. 18).
    measured_over_predicted: f64,
    /// The robot's camera (the prediction's resolution) and the frames' resolution differ
    /// when the robot file describes another camera.
    robot_columns: u32,
    robot_rows: u32,
}

fn response_comparison(
    args: &Args,
    report: &LoopReport,
) -> anyhow::Result<Option<ResponseComparison>> {
    let (name, robot) = match (&args.robot, &args.preset) {
        (None, None) => return Ok(None),
        (file, preset) => {
            let preset = preset.as_deref().unwrap_or("hyperion");
            let (robot, warnings) = parallax_design::load_robot(file.as_deref(), preset, &[], &[])
                .context("--robot / --preset")?;
            for w in warnings {
                eprintln!("note: {w}");
            }
            let name = file
                .as_ref()
                .map(|f| f.display().to_string())
                .unwrap_or_else(|| preset.to_string());
            (name, robot)
        }
    };
    let predicted = parallax_design::evaluate(&robot);
    let v = robot.robot.velocity_m_s;
    let measured = report.latency.median_ms;
    Ok(Some(ResponseComparison {
        robot: name,
        velocity_m_s: v,
        measured_t_response_ms: measured,
        measured_t_response_p99_ms: report.latency.p99_ms,
        measured_d_response_m: parallax_design::equations::response_distance_m(v, measured),
        predicted_t_response_stereo_ms: predicted.t_response_stereo_ms,
        predicted_t_response_ms: predicted.t_response_ms,
        predicted_d_response_m: predicted.d_response_m,
        measured_over_predicted: measured / predicted.t_response_ms.max(f64::MIN_POSITIVE),
        robot_columns: predicted.columns,
        robot_rows: predicted.rows,
    }))
}

fn print_response(r: &ResponseComparison) -> anyhow::Result<()> {
    outln!(
        "  response (robot {}, {} m/s, predicted for {}x{}):",
        r.robot,
        r.velocity_m_s,
        r.robot_columns,
        r.robot_rows
    );
    outln!(
        "    measured  T_response {:>8.1} ms (median; p99 {:.1})   D_response {:.3} m",
        r.measured_t_response_ms,
        r.measured_t_response_p99_ms,
        r.measured_d_response_m
    );
    outln!(
        "    predicted T_response {:>8.1} ms (eq. 18; eq. 4 {:.1})   D_response {:.3} m (eq. 6); measured/predicted {:.2}",
        r.predicted_t_response_ms,
        r.predicted_t_response_stereo_ms,
        r.predicted_d_response_m,
        r.measured_over_predicted
    );
    Ok(())
}

pub(crate) fn print_report(r: &LoopReport) -> anyhow::Result<()> {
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
    if r.skipped > 0 {
        outln!("  skipped {} input:", r.skipped);
        for (reason, n) in &r.skip_reasons {
            outln!("    {n} x {reason}");
        }
    }
    Ok(())
}
