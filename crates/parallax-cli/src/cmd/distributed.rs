//! `parallax distributed`: host 1 of distributed stereo over Zenoh (paper Figure 1), with
//! the measured T_response beside eq. 4's prediction T_stereo/N + T_network (N − 1)/N.
//! The measurement is `parallax_lab::distributed`; this module parses flags, starts the
//! workers and prints.

use parallax_matcher::Algorithm;
use std::ffi::OsString;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};
use parallax_lab::distributed::{
    measure_single_host, DistributedReport, FrameReport, Probe, RunInfo, SingleHost, StereoTimer,
};
use parallax_transport::secure::stereo_grants;
use parallax_transport::{Host, HostOptions, Role};

use crate::args::matcher::MatcherArgs;
use crate::args::pair_input::PairInputArgs;
use crate::args::session::SessionArgs;
use crate::spawn::{free_loopback_port, Children};

/// Arguments of `parallax distributed`.
#[derive(clap::Args)]
// Zenoh's `--mode` (peer/client) came first here: the SGM path set is `--sgm-mode`
#[command(mut_arg("sgm_mode", |a| a.long("sgm-mode").visible_alias(None)))]
pub struct Args {
    /// Number of hosts N, host 1 included (N − 1 workers).
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// Start the N − 1 workers as local processes (stopped at the end).
    #[arg(long)]
    pub spawn: bool,
    #[command(flatten)]
    pub input: PairInputArgs,
    /// Frames to run.
    #[arg(long, default_value_t = 10)]
    pub frames: usize,
    /// Single-host runs used to measure T_stereo (median) and the reference map before the
    /// frames; one more single-host run precedes every frame and feeds its prediction.
    #[arg(long, default_value_t = 5)]
    pub baseline_runs: usize,
    /// Probe round trips per band size used to measure T_network (median).
    #[arg(long, default_value_t = 20)]
    pub probe_runs: usize,
    /// A band not received this long after the frame started is recomputed by host 1
    /// (default: 3 x T_stereo + 250 ms).
    #[arg(long)]
    pub deadline_ms: Option<u64>,
    /// How long to wait for the N − 1 workers to appear, s.
    #[arg(long, default_value_t = 30.0)]
    pub join_timeout_s: f64,
    /// Matcher threads of each spawned worker.
    #[arg(long, default_value_t = 1)]
    pub worker_threads: usize,
    /// Every host holds the pair itself, as in the paper's Figure 1 (each host receives it
    /// from the cameras): host 1 sends triggers with the pair's digest instead of pixels.
    /// Workers must be started with `--local-pair` and the same input flags (--spawn does).
    #[arg(long)]
    pub pair_at_workers: bool,
    /// CPU cores shared by all hosts, for the CPU-limited prediction (default: this machine's).
    #[arg(long)]
    pub cores: Option<usize>,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    #[command(flatten)]
    pub session: SessionArgs,
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn spawn_workers(args: &Args, connect: &str, count: usize) -> anyhow::Result<Children> {
    let mut children = Children::default();
    for i in 1..=count {
        let mut flags: Vec<OsString> = vec!["worker".into()];
        flags.extend(
            args.session
                .child_flags(connect)
                .into_iter()
                .map(OsString::from),
        );
        flags.extend(["--threads".into(), args.worker_threads.to_string().into()]);
        flags.extend(["--id".into(), i.to_string().into()]);
        if args.pair_at_workers {
            flags.push("--local-pair".into());
            flags.extend(args.input.to_flags());
        }
        children.spawn_parallax(&flags, &format!("worker {i}"))?;
    }
    Ok(children)
}

/// Most hosts `--workers` may name: far beyond the paper's 3, and a cap on how many
/// processes `--spawn` starts on this machine.
const MAX_HOSTS: usize = 64;
/// Longest `--join-timeout-s`: one day.
const MAX_JOIN_TIMEOUT_S: f64 = 86_400.0;

/// Checks the counts and durations before any session or process is started.
fn validate(args: &Args) -> anyhow::Result<()> {
    if args.workers == 0 || args.workers > MAX_HOSTS {
        bail!(
            "--workers {}: expected 1..={MAX_HOSTS} hosts (1 = host 1 alone)",
            args.workers
        );
    }
    for (flag, n) in [
        ("--frames", args.frames),
        ("--baseline-runs", args.baseline_runs),
        ("--probe-runs", args.probe_runs),
    ] {
        if n == 0 {
            bail!("{flag} 0: expected at least 1");
        }
    }
    if !(args.join_timeout_s.is_finite()
        && (0.0..=MAX_JOIN_TIMEOUT_S).contains(&args.join_timeout_s))
    {
        bail!(
            "--join-timeout-s {}: expected 0..={MAX_JOIN_TIMEOUT_S} seconds",
            args.join_timeout_s
        );
    }
    if args.cores == Some(0) {
        bail!("--cores 0: expected at least 1 core");
    }
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    validate(&args)?;
    let params = args.matcher.params(Algorithm::Bm);
    params.validate()?;
    let (scene, left, right) = args.input.load()?;
    let mut session_args = args.session.clone();
    let mut children = Children::default();
    if args.spawn && args.workers > 1 && session_args.listen.is_empty() {
        session_args.listen.push(format!(
            "{}/127.0.0.1:{}",
            session_args.protocol(),
            free_loopback_port()?
        ));
    }
    let options = session_args.options_as(Role::Host, |keys| stereo_grants(keys, Role::Host))?;
    let session = options
        .open()
        .context("cannot open host 1's Zenoh session")?;
    if args.spawn && args.workers > 1 {
        let endpoint = session_args.listen[0].replace("0.0.0.0", "127.0.0.1");
        children = spawn_workers(&args, &endpoint, args.workers - 1)?;
    }

    // Single-host reference: T_stereo and the map every frame must equal.
    let single: SingleHost =
        measure_single_host(&params, &left, &right, args.workers, args.baseline_runs)?;
    // ... and measured again before every frame: this shared machine's speed drifts by tens
    // of percent over seconds, so each frame's prediction uses a T_stereo taken next to it.
    let mut baseline = StereoTimer::new(&params, &left, &right)?;
    let deadline = args
        .deadline_ms
        .map(Duration::from_millis)
        .unwrap_or_else(|| Duration::from_secs_f64((3.0 * single.t_stereo_ms + 250.0) / 1e3));
    let mut host = Host::new(
        &session,
        HostOptions {
            keys: session_args.keys(),
            max_workers: args.workers - 1,
            deadline,
            params: params.clone(),
            pair_at_workers: args.pair_at_workers,
        },
    )?;
    let joined = host.wait_for_workers(
        args.workers - 1,
        Duration::from_secs_f64(args.join_timeout_s),
    )?;
    outln!(
        "distributed stereo: {scene}, N = {} host(s), workers {:?}, single-host T_stereo {:.2} ms (min {:.2}), {}",
        args.workers, joined, single.t_stereo_ms, single.t_stereo_min_ms,
        match &args.session.tls {
            Some(dir) => format!("TLS with mutual certificates and access control ({})", dir.display()),
            None => "plain TCP (unauthenticated)".to_string(),
        }
    );

    // T_network for each N that a frame may use, and the pair message to each worker.
    let cores = args.cores.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let probe = Probe {
        worker: joined.first().copied(),
        hosts: args.workers,
        pair_at_workers: args.pair_at_workers,
        runs: args.probe_runs,
    };
    let (terms, pair_bytes) = probe.measure(&mut host, &single, &params, &left, &right, cores)?;

    outln!(
        "{:>5} {:>3} {:>14} {:>10} {:>17} {:>15} {:>9}",
        "frame",
        "N",
        "T_response ms",
        "eq. 4 ms",
        "eq. 4 CPU-ltd ms",
        "ext. model ms",
        "recovered"
    );
    let mut frames = Vec::new();
    let mut warned = std::collections::BTreeSet::new();
    for f in 0..args.frames {
        let t_stereo_frame = baseline.measure_ms(&left, &right)?;
        let out = host.run_frame(f as u64, &left, &right)?;
        for (worker, reason) in &out.refusals {
            if warned.insert(*worker) {
                eprintln!("warning: worker {worker} refused frame {f}: {reason}");
            }
        }
        let frame = FrameReport::new(out, &terms, t_stereo_frame, &single.reference);
        outln!(
            "{:>5} {:>3} {:>14.2} {:>10.2} {:>17.2} {:>15.2} {:>9}{}",
            frame.frame_id,
            frame.hosts,
            frame.t_response_ms,
            frame.t_predicted_ms,
            frame.t_predicted_cpu_limited_ms,
            frame.t_model_ms,
            frame.recovered_bands,
            if frame.identical_to_single_host {
                ""
            } else {
                "  MAP DIFFERS"
            }
        );
        frames.push(frame);
    }
    let info = RunInfo {
        workers: args.workers,
        pair_at_workers: args.pair_at_workers,
        width: left.width(),
        height: left.height(),
        scene,
        pair_message_bytes: pair_bytes,
        deadline,
    };
    let report = DistributedReport::new(info, &single, terms, frames, host.drops());
    print_summary(&report)?;
    if let Some(path) = &args.json {
        crate::out::write_file(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
        outln!("report -> {}", path.display());
    }
    drop(host);
    drop(children);
    parallax_transport::close(session)?;
    Ok(())
}

fn print_summary(report: &DistributedReport) -> anyhow::Result<()> {
    outln!(
        "median T_response {:.2} ms (min {:.2}), eq. 4 {:.2} ms, eq. 4 CPU-limited ({} cores) {:.2} ms; \
         extended model {:.2} ms; recovered bands {}; identical to single host: {}; dropped messages {}",
        report.median_t_response_ms,
        report.min_t_response_ms,
        report.median_t_predicted_ms,
        report.cores,
        report.median_t_predicted_cpu_limited_ms,
        report.median_t_model_ms,
        report.recovered_bands_total,
        report.identical_to_single_host,
        report.dropped_messages.total()
    );
    outln!(
        "best of all (minima): T_response {:.2} ms, eq. 4 {:.2} ms, eq. 4 CPU-limited {:.2} ms, extended model {:.2} ms",
        report.min_t_response_ms, report.best_t_predicted_ms, report.best_t_predicted_cpu_limited_ms, report.best_t_model_ms
    );
    outln!(
        "  speckle seam pass (serial) {:.3} ms; pair message {} B, one-way {:.3} ms",
        report.t_serial_ms,
        report.pair_message_bytes,
        report.t_pair_one_way_ms
    );
    for n in &report.network {
        outln!(
            "  N = {}: band message {} B, one-way {:.3} ms, T_network {:.3} ms",
            n.hosts,
            n.band_message_bytes,
            n.t_band_one_way_ms,
            n.t_network_ms
        );
    }
    Ok(())
}
