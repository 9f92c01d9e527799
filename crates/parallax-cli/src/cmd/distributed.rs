//! `parallax distributed`: host 1 of distributed stereo over Zenoh (paper Figure 1), with
//! the measured T_response beside eq. 4's prediction T_stereo/N + T_network (N − 1)/N.
//! Also owns the Zenoh session flags shared by `worker` and `bench net`.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use parallax_image::{GrayImage, Image};
use parallax_matcher::{BlockMatcher, MatcherParams};
use parallax_transport::bench::median;
use parallax_transport::keys::DEFAULT_KEY_PREFIX;
use parallax_transport::session::parse_override;
use parallax_transport::{
    split_rows, wire, FrameOutcome, Host, HostOptions, Keys, Mode, SessionOptions,
};
use serde::Serialize;
use wire::PairRows;

use super::matcher_args::MatcherArgs;
use super::pair_input::PairInputArgs;

/// Zenoh session flags (one session per process; endpoints are explicit).
#[derive(clap::Args, Clone, Debug)]
pub struct SessionArgs {
    /// Endpoint to listen on, tcp/ADDR:PORT (repeatable).
    #[arg(long, value_name = "tcp/ADDR:PORT")]
    pub listen: Vec<String>,
    /// Endpoint to connect to, tcp/ADDR:PORT (repeatable): a peer, or a router in client mode.
    #[arg(long, value_name = "tcp/ADDR:PORT")]
    pub connect: Vec<String>,
    /// Zenoh mode: peer (direct, default), client (through a zenohd router given with
    /// --connect) or router (this process routes for clients).
    #[arg(long, default_value = "peer")]
    pub mode: Mode,
    /// Turn multicast scouting on (off by default: endpoints are explicit).
    #[arg(long)]
    pub multicast_scouting: bool,
    /// Extra Zenoh configuration, KEY=JSON5 (repeatable), e.g.
    /// transport/link/tx/queue/batching/enabled=false.
    #[arg(long = "zenoh-config", value_name = "KEY=JSON5")]
    pub zenoh_config: Vec<String>,
    /// Use Zenoh's stock transport settings, without Parallax's tuning (for comparisons).
    #[arg(long)]
    pub stock_zenoh: bool,
    /// Key-expression prefix of all messages (hosts and workers must agree).
    #[arg(long, default_value = DEFAULT_KEY_PREFIX)]
    pub key_prefix: String,
}

impl SessionArgs {
    pub fn options(&self) -> anyhow::Result<SessionOptions> {
        let overrides = self
            .zenoh_config
            .iter()
            .map(|kv| parse_override(kv))
            .collect::<Result<Vec<_>, _>>()?;
        let options = SessionOptions {
            mode: self.mode,
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            multicast_scouting: self.multicast_scouting,
            stock_tuning: self.stock_zenoh,
            overrides,
        };
        options.settings()?; // validates endpoints early, with a clear message
        Ok(options)
    }

    pub fn keys(&self) -> Keys {
        Keys::new(self.key_prefix.clone())
    }

    /// The flags that make a child process join the same Zenoh setup through `connect`.
    pub fn child_flags(&self, connect: &str) -> Vec<String> {
        let mut f = vec![
            "--connect".to_string(),
            connect.to_string(),
            "--key-prefix".to_string(),
            self.key_prefix.clone(),
        ];
        for kv in &self.zenoh_config {
            f.push("--zenoh-config".into());
            f.push(kv.clone());
        }
        if self.stock_zenoh {
            f.push("--stock-zenoh".into());
        }
        f
    }
}

/// Flushes stdout so that a parent reading our lines sees them now.
pub fn flush_stdout() {
    let _ = std::io::stdout().flush();
}

/// A free TCP port on 127.0.0.1 (bound then released; the caller binds it right away).
pub fn free_loopback_port() -> anyhow::Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port")?;
    Ok(l.local_addr()?.port())
}

/// Child processes that are killed when dropped.
#[derive(Default)]
pub struct Children(pub Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Arguments of `parallax distributed`.
#[derive(clap::Args)]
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

#[derive(Serialize)]
struct FrameJson {
    frame_id: u64,
    hosts: usize,
    workers_used: Vec<u64>,
    t_response_ms: f64,
    /// Single-host T_stereo measured right before this frame (the prediction's input).
    t_stereo_ms: f64,
    t_predicted_ms: f64,
    t_predicted_cpu_limited_ms: f64,
    /// Eq. 4 extended with measured terms it leaves out (see `predict`).
    t_model_ms: f64,
    publish_ms: f64,
    recovered_bands: usize,
    identical_to_single_host: bool,
    bands: Vec<parallax_transport::BandReport>,
    /// Workers that refused their band (it was recovered), and why.
    refusals: Vec<RefusalJson>,
}

#[derive(Serialize)]
struct RefusalJson {
    worker_id: u64,
    reason: String,
}

#[derive(Serialize)]
struct NetworkJson {
    hosts: usize,
    band_message_bytes: usize,
    t_band_one_way_ms: f64,
    t_band_one_way_min_ms: f64,
    /// N × the one-way latency of one band: eq. 4's T_network for the whole map.
    t_network_ms: f64,
}

#[derive(Serialize)]
struct Report {
    workers: usize,
    /// The workers held the pair (triggers, no pixels over the network: eq. 4's assumption).
    pair_at_workers: bool,
    width: usize,
    height: usize,
    scene: String,
    cores: usize,
    frames: Vec<FrameJson>,
    min_t_response_ms: f64,
    median_t_response_ms: f64,
    median_t_predicted_ms: f64,
    median_t_predicted_cpu_limited_ms: f64,
    single_host_t_stereo_ms: f64,
    single_host_t_stereo_min_ms: f64,
    /// The seam pass of the speckle filter: host 1 runs it alone after merging.
    t_serial_ms: f64,
    /// One-way latency of a pair message: the rows one worker's band reads (host 1 sends one
    /// per worker; the largest of the split).
    t_pair_one_way_ms: f64,
    pair_message_bytes: usize,
    median_t_model_ms: f64,
    /// Predictions from the minima of the measurements, to compare with `min_t_response_ms`.
    best_t_predicted_ms: f64,
    best_t_predicted_cpu_limited_ms: f64,
    best_t_model_ms: f64,
    network: Vec<NetworkJson>,
    recovered_bands_total: usize,
    identical_to_single_host: bool,
    dropped_messages: wire::DropCounts,
    deadline_ms: f64,
}

fn same_bits(a: &Image<f32>, b: &Image<f32>) -> bool {
    a.width() == b.width()
        && a.height() == b.height()
        && a.data()
            .iter()
            .zip(b.data())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

fn min_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Single-host measurements, ms (medians of `runs`).
struct SingleHost {
    t_stereo_ms: f64,
    t_stereo_min_ms: f64,
    /// The seam pass of the speckle filter over a map merged from `hosts` bands: the part
    /// of the stereo that host 1 runs alone after merging.
    t_serial_ms: f64,
    t_serial_min_ms: f64,
    reference: Image<f32>,
}

fn single_host(
    params: &MatcherParams,
    left: &GrayImage,
    right: &GrayImage,
    hosts: usize,
    runs: usize,
) -> anyhow::Result<SingleHost> {
    let mut m = BlockMatcher::new(params.clone())?;
    let mut times = Vec::new();
    let mut serial = Vec::new();
    // warm-up, also the reference
    let mut reference = m.compute(left, right)?;
    // the map as host 1 merges it from `hosts` bands, before the seam pass
    let bands = parallax_transport::split_rows(left.height(), hosts);
    let starts: Vec<usize> = bands.iter().map(|b| b.start).collect();
    let mut merged = Image::new(
        left.width(),
        left.height(),
        parallax_image::INVALID_DISPARITY,
    );
    for rows in bands {
        let band = m.compute_rows_speckled(left, right, rows.clone())?;
        let w = left.width();
        merged.data_mut()[rows.start * w..rows.end * w].copy_from_slice(band.data());
    }
    let mut scratch = parallax_matcher::SpeckleScratch::default();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        reference = m.compute(left, right)?;
        times.push(ms(t.elapsed()));
        let mut unsettled = merged.clone();
        let t = Instant::now();
        parallax_transport::finish_merged(params, &mut unsettled, &starts, &mut scratch);
        serial.push(ms(t.elapsed()));
    }
    Ok(SingleHost {
        t_stereo_ms: median(&times),
        t_stereo_min_ms: times.iter().copied().fold(f64::INFINITY, f64::min),
        t_serial_ms: median(&serial),
        t_serial_min_ms: min_of(&serial),
        reference,
    })
}

fn spawn_workers(args: &Args, connect: &str, count: usize) -> anyhow::Result<Children> {
    let exe = std::env::current_exe().context("locating the parallax executable")?;
    let mut children = Children::default();
    for i in 0..count {
        let mut cmd = Command::new(&exe);
        cmd.arg("worker")
            .args(args.session.child_flags(connect))
            .args([
                "--threads",
                &args.worker_threads.to_string(),
                "--id",
                &(i + 1).to_string(),
            ]);
        if args.pair_at_workers {
            cmd.arg("--local-pair").args(args.input.to_flags());
        }
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        children.0.push(
            cmd.spawn()
                .with_context(|| format!("starting worker {}", i + 1))?,
        );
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
    super::out::prepare_optional_output("--json", args.json.as_deref())?;
    validate(&args)?;
    let params = args.matcher.params();
    params.validate()?;
    let (scene, left, right) = args.input.load()?;
    let mut session_args = args.session.clone();
    let mut children = Children::default();
    if args.spawn && args.workers > 1 && session_args.listen.is_empty() {
        session_args
            .listen
            .push(format!("tcp/127.0.0.1:{}", free_loopback_port()?));
    }
    let options = session_args.options()?;
    let session = options
        .open()
        .context("cannot open host 1's Zenoh session")?;
    if args.spawn && args.workers > 1 {
        let endpoint = session_args.listen[0].replace("0.0.0.0", "127.0.0.1");
        children = spawn_workers(&args, &endpoint, args.workers - 1)?;
    }

    // Single-host reference: T_stereo and the map every frame must equal.
    let SingleHost {
        t_stereo_ms,
        t_stereo_min_ms,
        t_serial_ms,
        t_serial_min_ms,
        reference,
    } = single_host(&params, &left, &right, args.workers, args.baseline_runs)?;
    // ... and measured again before every frame: this shared machine's speed drifts by tens
    // of percent over seconds, so each frame's prediction uses a T_stereo taken next to it.
    let mut baseline = BlockMatcher::new(params.clone())?;
    let mut baseline_out = Image::new(
        left.width(),
        left.height(),
        parallax_image::INVALID_DISPARITY,
    );
    baseline.compute_into(&left, &right, &mut baseline_out)?;
    let deadline = args
        .deadline_ms
        .map(Duration::from_millis)
        .unwrap_or_else(|| Duration::from_secs_f64((3.0 * t_stereo_ms + 250.0) / 1e3));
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
        "distributed stereo: {scene}, N = {} host(s), workers {:?}, single-host T_stereo {:.2} ms (min {:.2})",
        args.workers, joined, t_stereo_ms, t_stereo_min_ms
    );

    // T_network for each N that a frame may use: one-way latency of one band message.
    let mut network = Vec::new();
    for hosts in 2..=args.workers {
        let rows = split_rows(left.height(), hosts)[hosts - 1].clone();
        let band = reference.crop_rows(rows.start, rows.end);
        let bytes = wire::band_message_bytes(&band);
        let lat = host.probe(
            joined[0],
            bytes,
            args.probe_runs.max(1),
            Duration::from_secs(60),
        )?;
        let lat_ms: Vec<f64> = lat.into_iter().map(ms).collect();
        let t_band = median(&lat_ms);
        network.push(NetworkJson {
            hosts,
            band_message_bytes: bytes,
            t_band_one_way_ms: t_band,
            t_band_one_way_min_ms: min_of(&lat_ms),
            t_network_ms: hosts as f64 * t_band,
        });
    }
    // what host 1 sends each worker: the rows its band reads (the largest of the split), or
    // a trigger when the workers hold the pair
    let mut pair_bytes = 0;
    for rows in parallax_transport::split_rows(left.height(), args.workers)
        .into_iter()
        .skip(1)
    {
        let what = if args.pair_at_workers {
            PairRows::Trigger { digest: 0 }
        } else {
            PairRows::Carried(params.input_rows(rows, left.height()))
        };
        let m = wire::encode_pair(0, &params, &[], &left, &right, what)?;
        pair_bytes = pair_bytes.max(m.len());
    }
    let (t_pair_ms, t_pair_min_ms) = if args.workers > 1 {
        let lat = host.probe(
            joined[0],
            pair_bytes,
            args.probe_runs.clamp(1, 5),
            Duration::from_secs(120),
        )?;
        let lat_ms: Vec<f64> = lat.into_iter().map(ms).collect();
        (median(&lat_ms), min_of(&lat_ms))
    } else {
        (0.0, 0.0)
    };
    let cores = args.cores.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    // Eq. 4; eq. 4 with at most `cores` hosts computing at once; and the model extended with
    // the terms eq. 4 leaves out, each measured on its own: host 1 sends the pair to each
    // worker in turn, and the speckle filter's seam pass runs on host 1 after merging.
    // `best` uses the minima of every measurement (the paper's "100-best" method), else medians.
    let predict_with = |hosts: usize, best: bool, t_stereo: f64| -> (f64, f64, f64) {
        let (t_serial, t_pair) = if best {
            (t_serial_min_ms, t_pair_min_ms)
        } else {
            (t_serial_ms, t_pair_ms)
        };
        let t_net = network.iter().find(|n| n.hosts == hosts).map_or(0.0, |n| {
            let one_way = if best {
                n.t_band_one_way_min_ms
            } else {
                n.t_band_one_way_ms
            };
            hosts as f64 * one_way
        });
        let k = hosts as f64;
        let net = t_net * (k - 1.0) / k;
        let parallel = hosts.min(cores) as f64;
        let model = (k - 1.0) * t_pair + t_serial + (t_stereo - t_serial) / parallel + net;
        (t_stereo / k + net, t_stereo / parallel + net, model)
    };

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
    let mut t_stereo_all = Vec::new();
    let mut warned = std::collections::BTreeSet::new();
    for f in 0..args.frames {
        let t = Instant::now();
        baseline.compute_into(&left, &right, &mut baseline_out)?;
        let t_stereo_frame = ms(t.elapsed());
        t_stereo_all.push(t_stereo_frame);
        let out: FrameOutcome = host.run_frame(f as u64, &left, &right)?;
        for (worker, reason) in &out.refusals {
            if warned.insert(*worker) {
                eprintln!("warning: worker {worker} refused frame {f}: {reason}");
            }
        }
        let hosts = out.workers_used.len() + 1;
        let (pred, pred_cpu, model) = predict_with(hosts, false, t_stereo_frame);
        let frame = FrameJson {
            frame_id: out.frame_id,
            hosts,
            workers_used: out.workers_used.clone(),
            t_response_ms: ms(out.t_response),
            t_stereo_ms: t_stereo_frame,
            t_predicted_ms: pred,
            t_predicted_cpu_limited_ms: pred_cpu,
            t_model_ms: model,
            publish_ms: out.publish_ms,
            recovered_bands: out.recovered_bands,
            identical_to_single_host: same_bits(&out.disparity, &reference),
            bands: out.bands,
            refusals: out
                .refusals
                .into_iter()
                .map(|(worker_id, reason)| RefusalJson { worker_id, reason })
                .collect(),
        };
        outln!(
            "{:>5} {:>3} {:>14.2} {:>10.2} {:>17.2} {:>15.2} {:>9}{}",
            frame.frame_id,
            hosts,
            frame.t_response_ms,
            pred,
            pred_cpu,
            model,
            frame.recovered_bands,
            if frame.identical_to_single_host {
                ""
            } else {
                "  MAP DIFFERS"
            }
        );
        frames.push(frame);
    }
    let col = |f: fn(&FrameJson) -> f64| frames.iter().map(f).collect::<Vec<f64>>();
    let t_resp = col(|f| f.t_response_ms);
    // the interleaved single-host runs are T_stereo measurements like the first ones
    let t_stereo_min_ms = t_stereo_all.iter().copied().fold(t_stereo_min_ms, f64::min);
    let t_stereo_ms = if t_stereo_all.is_empty() {
        t_stereo_ms
    } else {
        median(&t_stereo_all)
    };
    let best = predict_with(args.workers, true, t_stereo_min_ms);
    let report = Report {
        workers: args.workers,
        pair_at_workers: args.pair_at_workers,
        width: left.width(),
        height: left.height(),
        scene,
        cores,
        min_t_response_ms: t_resp.iter().copied().fold(f64::INFINITY, f64::min),
        median_t_response_ms: median(&t_resp),
        median_t_predicted_ms: median(&col(|f| f.t_predicted_ms)),
        median_t_predicted_cpu_limited_ms: median(&col(|f| f.t_predicted_cpu_limited_ms)),
        single_host_t_stereo_ms: t_stereo_ms,
        single_host_t_stereo_min_ms: t_stereo_min_ms,
        t_serial_ms,
        t_pair_one_way_ms: t_pair_ms,
        pair_message_bytes: pair_bytes,
        median_t_model_ms: median(&col(|f| f.t_model_ms)),
        best_t_predicted_ms: best.0,
        best_t_predicted_cpu_limited_ms: best.1,
        best_t_model_ms: best.2,
        network,
        recovered_bands_total: frames.iter().map(|f| f.recovered_bands).sum(),
        identical_to_single_host: frames.iter().all(|f| f.identical_to_single_host),
        dropped_messages: host.drops(),
        deadline_ms: ms(deadline),
        frames,
    };
    outln!(
        "median T_response {:.2} ms (min {:.2}), eq. 4 {:.2} ms, eq. 4 CPU-limited ({} cores) {:.2} ms; \
         extended model {:.2} ms; recovered bands {}; identical to single host: {}; dropped messages {}",
        report.median_t_response_ms,
        report.min_t_response_ms,
        report.median_t_predicted_ms,
        cores,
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
        t_serial_ms,
        pair_bytes,
        t_pair_ms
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
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    drop(host);
    drop(children);
    parallax_transport::close(session)?;
    Ok(())
}
