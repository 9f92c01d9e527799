//! `parallax ros2`: the engine as a live ROS 2 node. The same loop as `parallax run`
//! (`parallax_pipeline::run_source_with`) with a ROS 2 source and sink from
//! `parallax_ros2`; this command parses flags, handles Ctrl-C and prints the report.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Context;
use parallax_matcher::Algorithm;
use parallax_pipeline::{run_source_with, FrameSink, RunOptions, StereoSink};
use parallax_ros::convert::DisparityRange;
use parallax_ros2::{QosChoice, Ros2Node, Ros2NodeOptions, Ros2SourceOptions};
use parallax_stereo::EngineConfig;
use parallax_terrain::RenderOptions;

use crate::args::matcher::MatcherArgs;
use crate::args::pose::PoseArgs;
use crate::args::preprocess::AlphaArgs;
use crate::args::terrain_map::TerrainMapArgs;
use crate::args::topics::TopicArgs;

/// The `--qos` choices.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum QosArg {
    /// As stereo_image_proc: best-effort sensor-data subscriptions (keep last 5), which take
    /// reliable and best-effort cameras alike; reliable publishers (keep last 10).
    SensorData,
    /// Reliable subscriptions and publishers (keep last 10); only reliable cameras match.
    Reliable,
}

/// Arguments of `parallax ros2`.
///
/// Subscribes NS/left/image_raw and NS/right/image_raw (sensor_msgs/msg/Image mono8,
/// mono16, rgb8, bgr8, rgba8, bgra8; with `--compressed`, CompressedImage png / jpeg on
/// NS/left/image_raw/compressed), NS/left/camera_info and NS/right/camera_info
/// (`--rectified`: NS/left/image_rect and NS/right/image_rect, only the CameraInfos' P
/// used), paired by header stamp, and with `--odom-topic` nav_msgs/msg/Odometry. Publishes,
/// stamped like the input left image, NS/disparity (stereo_msgs/DisparityImage) and
/// NS/points2 (sensor_msgs/PointCloud2, the left optical frame) as soon as the pair is
/// matched, then /terrain/grid
/// (nav_msgs/OccupancyGrid, frame parallax_ground) and, with odometry, /terrain/map (the
/// fused map, frame parallax_map: the first frame's ground frame, reaching
/// --map-radius-m from it). When the engine falls behind, the latest pair wins (older
/// ones dropped and counted). Input that cannot make a frame (an unknown encoding, a
/// CameraInfo for another size, images that never pair) is counted by cause and warned
/// about once; the node keeps running. Ctrl-C (or SIGTERM) stops it: the report is
/// printed and --json written.
///
/// The wire protocol is DDS/RTPS with CDR (pure Rust, ros2-client on RustDDS), as the
/// DDS-based rmw layers speak it: ordinary rclpy / rclcpp nodes on the same domain
/// (--domain-id, default ROS_DOMAIN_ID, else 0) see it as a node (tested with rclpy 9 on
/// rmw_fastrtps_cpp). The large messages (disparity, points2) are paced and repaired so
/// that a subscriber on Fast DDS's default socket buffers gets them promptly (RustDDS with
/// a patch: see the README).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  parallax ros2 --namespace /stereo --camera-height-m 1.44 --tilt-deg 15\n  ROS_DOMAIN_ID=7 parallax ros2 --odom-topic /odom --qos reliable --camera-height-m 1.44 --tilt-deg 15 --json node.json\n\nWrites: --json FILE on exit (frames_in, frames_out, dropped, stages [median_ms, max_ms], latency [median_ms, p99_ms, max_ms], fps, slowest_stage_fps, skipped, skip_reasons)."
)]
pub struct Args {
    #[command(flatten)]
    pub topics: TopicArgs,
    /// The images are rectified (default topics NS/{left,right}/image_rect): use only the
    /// CameraInfos' P (no remap).
    #[arg(long)]
    pub rectified: bool,
    /// The image topics carry sensor_msgs/msg/CompressedImage (png / jpeg; default topics
    /// gain image_transport's /compressed).
    #[arg(long)]
    pub compressed: bool,
    /// The robot's odometry (nav_msgs/msg/Odometry): each frame takes the pose nearest its
    /// stamp (within 100 ms; a frame without one is skipped and counted), and /terrain/map,
    /// the fused map, is published.
    #[arg(long)]
    pub odom_topic: Option<String>,
    /// How far the fused map reaches from the first frame, m (the drive is not known
    /// ahead: the grid is one frame's extent grown by this every way).
    #[arg(long, default_value_t = 20.0)]
    pub map_radius_m: f64,
    /// Pair left and right images whose stamps differ by at most this, ms (default 0: equal
    /// stamps only).
    #[arg(long, default_value_t = 0.0)]
    pub sync_tolerance_ms: f64,
    /// The DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    pub domain_id: Option<u16>,
    /// QoS of the subscriptions and publishers (default: as stereo_image_proc).
    #[arg(long, value_enum, default_value = "sensor-data")]
    pub qos: QosArg,
    /// The node's name.
    #[arg(long, default_value = "parallax")]
    pub node_name: String,
    /// Stop after this many frames (default: until Ctrl-C).
    #[arg(long)]
    pub max_frames: Option<usize>,
    #[command(flatten)]
    pub pose: PoseArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    #[command(flatten)]
    pub rectification: AlphaArgs,
    #[command(flatten)]
    pub map: TerrainMapArgs,
    /// Write the loop's measurements as JSON when the node stops.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `--domain-id`, else `ROS_DOMAIN_ID`, else 0.
fn domain_id(flag: Option<u16>) -> anyhow::Result<u16> {
    let id = match flag {
        Some(id) => id,
        None => match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v.trim().parse::<u16>().map_err(|_| {
                anyhow::anyhow!("ROS_DOMAIN_ID must be a domain number 0-232, got `{v}`")
            })?,
            _ => 0,
        },
    };
    // RTPS port mapping: 7400 + 250 * domain must stay below 65536
    anyhow::ensure!(id <= 232, "the DDS domain must be 0-232, got {id}");
    Ok(id)
}

pub fn run_command(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    let Some(ground) = args.pose.pose_if_both()? else {
        anyhow::bail!("ros2 needs --camera-height-m and --tilt-deg (the cameras' mount over the ground) for its maps");
    };
    anyhow::ensure!(
        args.sync_tolerance_ms.is_finite() && args.sync_tolerance_ms >= 0.0,
        "--sync-tolerance-ms must be a number of milliseconds >= 0, got {}",
        args.sync_tolerance_ms
    );
    anyhow::ensure!(
        args.map_radius_m.is_finite() && args.map_radius_m >= 0.0,
        "--map-radius-m must be a number of metres >= 0, got {}",
        args.map_radius_m
    );
    if args.max_frames == Some(0) {
        anyhow::bail!("--max-frames must be at least 1");
    }
    args.map.mapper()?; // the map options, checked with their flags' names
    let domain_id = domain_id(args.domain_id)?;

    let topics = args.topics.topics(|raw| {
        let t = if args.rectified {
            raw.replace("/image_raw", "/image_rect")
        } else {
            raw
        };
        if args.compressed {
            format!("{t}/compressed")
        } else {
            t
        }
    })?;
    let matcher = args.matcher.params(Algorithm::Sgm);
    let node_options = Ros2NodeOptions {
        domain_id,
        node_name: args.node_name.clone(),
        node_namespace: "/".into(),
        qos: match args.qos {
            QosArg::SensorData => QosChoice::SensorData,
            QosArg::Reliable => QosChoice::Reliable,
        },
        source: Ros2SourceOptions {
            topics: topics.clone(),
            compressed: args.compressed,
            rectified: args.rectified,
            sync_tolerance_ns: (args.sync_tolerance_ms * 1e6).round() as u64,
            odom_topic: args.odom_topic.clone(),
            map_radius_m: args.map_radius_m,
            max_frames: args.max_frames,
        },
        output_namespace: args.topics.namespace.clone(),
        range: DisparityRange::of_search(matcher.min_disparity, matcher.disparity_range),
    };

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                // a second Ctrl-C while the first is being handled: leave at once
                std::process::exit(130);
            }
        })
        .context("installing the Ctrl-C handler")?;
    }
    let warn: parallax_ros2::Warn = Arc::new(|w: &str| eprintln!("warning: {w}"));
    let (node, mut source, stereo_sink, sink) =
        Ros2Node::open(&node_options, stop, warn).context("starting the ROS 2 node")?;
    eprintln!(
        "ROS 2 node /{} on domain {domain_id}: subscribed {}, {}, {}, {}{}; publishing {} (Ctrl-C stops)",
        args.node_name,
        topics.left,
        topics.right,
        topics.left_info,
        topics.right_info,
        args.odom_topic
            .as_ref()
            .map(|t| format!(", {t}"))
            .unwrap_or_default(),
        node.published.join(", ")
    );

    let options = RunOptions {
        engine: EngineConfig {
            matcher,
            alpha: args.rectification.alpha,
            cloud: true,
            ground: Some(ground),
            cloud_intensity: false,
            max_range_m: None,
        },
        terrain: args.map.params(),
        fusion: args.map.fusion_params(),
        render: RenderOptions {
            caption: None,
            ..args.map.render_options()?
        },
        disparity_sigma_px: args.map.matcher_sigma_px(),
        // drop-oldest queues of one frame: the newest pair is the next one matched
        realtime: true,
        fps: None,
        queue_capacity: 1,
        out: None,
        out_bag: None,
    };
    let terminal = std::io::stderr().is_terminal();
    let progress = |done: usize, _total: usize, dropped: usize, latency_ms: f64| {
        if terminal {
            eprint!("\rframe {done}, {dropped} dropped, latency {latency_ms:.1} ms   ");
        }
    };
    let stereo_sinks: Vec<Box<dyn StereoSink>> = vec![Box::new(stereo_sink)];
    let sinks: Vec<Box<dyn FrameSink>> = vec![Box::new(sink)];
    let report = run_source_with(&mut source, &options, stereo_sinks, sinks, &progress)?;
    drop(node);
    if terminal {
        eprintln!();
    }
    super::run::print_report(&report)?;
    if let Some(path) = &args.json {
        crate::out::write_file(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
        outln!("report -> {}", path.display());
    }
    if let Some(e) = &report.source_error {
        anyhow::bail!(
            "{e} (the {} frames before it were processed and published)",
            report.frames_out
        );
    }
    Ok(())
}
