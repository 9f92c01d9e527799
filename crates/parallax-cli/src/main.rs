//! `parallax`: the command-line front of the Parallax stereo-perception toolkit.

use clap::{Parser, Subcommand};

#[macro_use]
mod out;
mod args;
mod cmd;
mod diagnose;
mod spawn;

/// Parallax — stereo perception for mobile robots, after Wagner et al., "Principles of
/// Computer System Design for Stereo Perception" (CMU-RI-TR-02-01, 2002).
///
/// Design a robot's stereo computer from the paper's configuration equations, run the
/// stereo engine (rectify → disparity at 1/8 pixel → point cloud), map terrain, distribute
/// stereo over hosts on Zenoh, and measure all of it.
#[derive(Parser)]
#[command(
    name = "parallax",
    version,
    propagate_version = true,
    max_term_width = 100
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole story on a built-in default (start here).
    #[command(
        after_help = "Example:\n  parallax demo                      # writes into ./out/demo (--out DIR to change)\n\nWrites: DIR/scene/ (im0.png, im1.png, calib.txt, disp0GT.pfm, heightGT.pfm, heightGT.json, rocks.json), DIR/disparity.pfm, DIR/terrain/ (map.png, goodness.pfm, elevation.pfm, count.pfm, map.json); the tables go to stdout."
    )]
    Demo(cmd::demo::Args),
    /// Evaluate the configuration equations (eq. 1-18) for one robot.
    Design(cmd::design::DesignArgs),
    /// Explore CPU x CPU count x resolution and rank feasible configurations by power.
    Sweep(cmd::design::SweepArgs),
    /// Inspect stereo calibration files.
    #[command(subcommand)]
    Calib(cmd::calib::CalibCommand),
    /// Calibrate a stereo rig from chessboard pairs.
    #[command(
        after_help = "Example:\n  parallax calibrate --left 'calib/left*.jpg' --right 'calib/right*.jpg' --board 9x6 --square-m 0.025 --out rig.yaml --json report.json --plot report.png\n\nPairs are the two patterns' matches in name order; a pair whose board is not found in both images is dropped and reported. Each camera is calibrated alone (Zhang start, Levenberg-Marquardt), then both with R, T together; the report gives the stereo RMS reprojection error, each view's, the views dropped and why, and the share of the image the corners cover.\n\nWrites: OUT (--format auto: OpenCV YAML, or Parallax TOML for a .toml name; ros: OUT_left.yaml + OUT_right.yaml; all: OUT.yaml, OUT_left.yaml, OUT_right.yaml, OUT.toml), --json FILE (the report), --plot FILE.png (corner coverage and residuals); the report to stdout. Every rig file reads back with `parallax calib show` and rectifies with `parallax rectify --calib`."
    )]
    Calibrate(cmd::calibrate::Args),
    /// Rectify a stereo pair from its calibration.
    #[command(
        after_help = "Example:\n  parallax rectify --left L.png --right R.png --calib crates/parallax-stereo/calib/mynteye_s.yml --out rect/\n\nWrites: OUT/left.png, right.png, calib.txt (the rectified rig), and with --maps left_map_x.pfm, left_map_y.pfm, right_map_x.pfm, right_map_y.pfm."
    )]
    Rectify(cmd::rectify::Args),
    /// Compute the disparity map of a stereo pair.
    #[command(
        after_help = "Examples:\n  parallax disparity --left im0.png --right im1.png --num-disparities 64 --out d.pfm\n  parallax disparity --left L.png --right R.png --calib rig.yml --algorithm bm --out d.png --timings\n\nWrites: OUT (.pfm: float pixels, inf = none; .png: 16-bit, value/256 px, 0 = none); with --depth FILE the depth image (.png: ROS 16UC1 mm, 0 = none; .pfm: ROS 32FC1 m, inf = none); with --color FILE.png a colourised picture with its colour bar. Default algorithm: sgm."
    )]
    Disparity(cmd::disparity::Args),
    /// Compute a point cloud (PLY) from a stereo pair.
    #[command(
        after_help = "Example:\n  parallax cloud --left L.png --right R.png --calib calib.txt --camera-height-m 1.44 --tilt-deg 15 --out cloud.ply\n\nWrites: OUT (PLY, binary little-endian unless --ascii; a `comment frame` line names its frame: camera_optical, ground, or with --rep103 ground_rep103 = x forward, y left, z up; --organized keeps one point per pixel, NaN for none, with `comment organized W H`)."
    )]
    Cloud(cmd::cloud::Args),
    /// Build a 2.5-D terrain map with goodness from a cloud or a stereo pair.
    #[command(
        after_help = "Examples:\n  parallax terrain --cloud cloud.ply --out map/\n  parallax terrain --left L.png --right R.png --calib calib.txt --camera-height-m 1.44 --tilt-deg 15 --out map/\n  parallax terrain --sequence drive/ --camera-height-m 1.44 --tilt-deg 15 --out fused/\n\nWrites: OUT/map.png, overlay.png (with a pair), goodness.pfm, elevation.pfm, count.pfm, map.json (and variance.pfm for --sequence)."
    )]
    Terrain(cmd::terrain::Args),
    /// Benchmarks in the paper's manner (100-best).
    #[command(subcommand)]
    Bench(cmd::BenchCommand),
    /// Fit alpha, beta and scaling exponents from benchmark results.
    Fit(cmd::fit::Args),
    /// Render a synthetic rock field with exact ground truth.
    #[command(
        after_help = "Examples:\n  parallax render --seed 7 --out scenes/s7\n  parallax render --frames 8 --step-m 0.5 --out drive/\n\nWrites: OUT/im0.png, im1.png, calib.txt, disp0GT.pfm, heightGT.pfm, heightGT.json, rocks.json (per frame_NNN/ with --frames, and poses.txt)."
    )]
    Render(cmd::render::Args),
    /// Score terrain-map fidelity against ground truth across resolutions and cells.
    #[command(
        after_help = "Example:\n  parallax fidelity --scenes scenes/* --json fidelity.json --out report/ --fit\n\nColumns: known_m = range out to which cells are known (m); recall = rocks >= 0.2 m inside it covered by an unsafe cell; rocks = how many were scored; FA = false alarms (truly safe known cells called unsafe); det_m = measured detection range (m, > = lower bound); eq12_m = the paper's eq. 12 y_max; acuity_m = the acuity model's prediction; sigma = disparity noise against GT (px); dens = share of pixels with a disparity.\nWrites: --json FILE, and with --out DIR a map figure per scene and a recall-against-range plot per cell."
    )]
    Fidelity(cmd::fidelity::Args),
    /// Serve disparity bands to a distributed host 1 over Zenoh.
    Worker(cmd::worker::Args),
    /// Run the engine on a stream of frames (decode → stereo → terrain on their own
    /// threads) and measure the loop: stage times, latency, fps, drops.
    Run(cmd::run::Args),
    /// Run the engine as a live ROS 2 node (DDS/RTPS, talks to rclpy / rclcpp nodes):
    /// stereo topics in; disparity, cloud and terrain maps out.
    Ros2(cmd::ros2::Args),
    /// Run stereo distributed over N hosts (paper Figure 1) and check eq. 4.
    #[command(
        after_help = "Examples:\n  parallax distributed --workers 3 --spawn --frames 20 --json d.json\n  parallax distributed --workers 3 --spawn --algorithm sgm --json d.json   # reports differ_over_1px_fraction\n\nWrites: --json FILE (the report: frames, predictions, network terms, identical_to_single_host)."
    )]
    Distributed(cmd::distributed::Args),
    /// Make a CA and host and worker certificates for the secure mode (`--tls DIR`).
    #[command(
        after_help = "Example:\n  parallax keys --out cluster/ --workers 2\n  parallax distributed --tls cluster/ --workers 3 --spawn\n\nWrites: OUT/ca.pem, host.pem, host.key, worker-K.pem and worker-K.key for K = 1..N (keys mode 0600; the CA's private key is not kept)."
    )]
    Keys(cmd::keys::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Design(a) => cmd::design::run_design(a),
        Command::Sweep(a) => cmd::design::run_sweep(a),
        Command::Calib(c) => cmd::calib::run(c),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Rectify(a) => cmd::rectify::run(a),
        Command::Run(a) => cmd::run::run_command(a),
        Command::Ros2(a) => cmd::ros2::run_command(a),
        Command::Disparity(a) => cmd::disparity::run(a),
        Command::Cloud(a) => cmd::cloud::run(a),
        Command::Terrain(a) => cmd::terrain::run(a),
        Command::Bench(cmd::BenchCommand::Stereo(a)) => cmd::bench_stereo::run(a),
        Command::Bench(cmd::BenchCommand::Net(a)) => cmd::bench_net::run(a),
        Command::Fit(a) => cmd::fit::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Fidelity(a) => cmd::fidelity::run(a),
        Command::Worker(a) => cmd::worker::run(a),
        Command::Distributed(a) => cmd::distributed::run(a),
        Command::Keys(a) => cmd::keys::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if out::is_broken_pipe(&e) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            std::process::ExitCode::from(2)
        }
    }
}

/// The error and its causes joined by `: ` (anyhow's `{:#}`). Every library error keeps its
/// cause either as its source or in its own text, never both, so each cause is printed once.
fn error_chain(e: &anyhow::Error) -> String {
    format!("{e:#}")
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    /// clap's own consistency checks (unique ids and flags across flattened groups).
    #[test]
    fn every_command_line_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }

    #[test]
    fn error_chain_joins_every_cause_once_in_order() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "file not found");
        let inner = anyhow::Error::new(io).context("x.png");
        let e = inner.context("loading scene s");
        assert_eq!(error_chain(&e), "loading scene s: x.png: file not found");
        let plain = anyhow::anyhow!("disk full").context("writing y.pfm");
        assert_eq!(error_chain(&plain), "writing y.pfm: disk full");
        // Nothing is matched or dropped: a cause that repeats its context shows as it is.
        let twice = anyhow::anyhow!("x.png").context("x.png");
        assert_eq!(error_chain(&twice), "x.png: x.png");
    }
}
