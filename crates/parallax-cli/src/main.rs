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
    Demo(cmd::demo::Args),
    /// Evaluate the configuration equations (eq. 1-18) for one robot.
    Design(cmd::design::DesignArgs),
    /// Explore CPU x CPU count x resolution and rank feasible configurations by power.
    Sweep(cmd::design::SweepArgs),
    /// Inspect stereo calibration files.
    #[command(subcommand)]
    Calib(cmd::calib::CalibCommand),
    /// Rectify a stereo pair from its calibration.
    Rectify(cmd::rectify::Args),
    /// Compute the disparity map of a stereo pair.
    Disparity(cmd::disparity::Args),
    /// Compute a point cloud (PLY) from a stereo pair.
    Cloud(cmd::cloud::Args),
    /// Build a 2.5-D terrain map with goodness from a cloud or a stereo pair.
    Terrain(cmd::terrain::Args),
    /// Benchmarks in the paper's manner (100-best).
    #[command(subcommand)]
    Bench(cmd::BenchCommand),
    /// Fit alpha, beta and scaling exponents from benchmark results.
    Fit(cmd::fit::Args),
    /// Render a synthetic rock field with exact ground truth.
    Render(cmd::render::Args),
    /// Score terrain-map fidelity against ground truth across resolutions and cells.
    Fidelity(cmd::fidelity::Args),
    /// Serve disparity bands to a distributed host 1 over Zenoh.
    Worker(cmd::worker::Args),
    /// Run stereo distributed over N hosts (paper Figure 1) and check eq. 4.
    Distributed(cmd::distributed::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Design(a) => cmd::design::run_design(a),
        Command::Sweep(a) => cmd::design::run_sweep(a),
        Command::Calib(c) => cmd::calib::run(c),
        Command::Rectify(a) => cmd::rectify::run(a),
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
