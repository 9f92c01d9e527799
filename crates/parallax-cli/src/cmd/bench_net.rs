//! `parallax bench net`: ping-pong message latency (round trip / 2) against message size
//! over Zenoh or raw TCP, as the paper measured IPC (Figure 4), with bandwidth efficiency
//! when the link rate is known and a log-log plot.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use parallax_lab::net_plot::{write_net_plot, LatencySeries};
use parallax_transport::bench::{
    self, BenchOptions, BenchTransport, SizeResult, CONNECT_TIMEOUT, PAPER_SIZES_BYTES,
};
use parallax_transport::secure::bench_grants;
use parallax_transport::session::socket_addr_of;
use parallax_transport::{Role, SessionOptions, TransportError};
use serde::Serialize;

use crate::args::session::SessionArgs;
use crate::spawn::{free_loopback_port, Children};

/// Arguments of `parallax bench net`.
#[derive(clap::Args)]
pub struct Args {
    /// Transport(s) to measure: zenoh (over plain TCP), zenoh-tls (Zenoh over TLS with mutual
    /// certificates and access control; needs --tls DIR: host 1's certificate measures,
    /// worker 1's echoes), tcp (raw std::net with TCP_NODELAY, the baseline), or several as
    /// zenoh,zenoh-tls,tcp (only without explicit endpoints). Default: zenoh, and with --tls
    /// zenoh,zenoh-tls (TLS against plain TCP in the same run).
    #[arg(long, value_delimiter = ',')]
    pub transport: Vec<BenchTransport>,
    /// Message sizes, bytes.
    #[arg(long, value_delimiter = ',', default_values_t = PAPER_SIZES_BYTES)]
    pub sizes: Vec<usize>,
    /// Round trips per size (a size stops early after --max-seconds-per-size).
    #[arg(long, default_value_t = 20)]
    pub runs: usize,
    /// Round trips discarded before measuring each size.
    #[arg(long, default_value_t = 2)]
    pub warmup: usize,
    /// Time budget per size, s (at least 3 round trips are always made).
    #[arg(long, default_value_t = 30.0)]
    pub max_seconds_per_size: f64,
    /// Link rate, Mbit/s: adds efficiency = payload bits / (latency x rate).
    #[arg(long)]
    pub link_mbit: Option<f64>,
    #[command(flatten)]
    pub session: SessionArgs,
    /// Be the echo side (with --listen or --connect) instead of measuring.
    #[arg(long)]
    pub echo: bool,
    /// Write the results as JSON (one object, or a list with several transports).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a log-log PNG plot of latency against size (Figure 4 style).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Title of the plot.
    #[arg(long, default_value = "one-way latency (round trip / 2)")]
    pub title: String,
}

#[derive(Serialize)]
struct TransportResults {
    transport: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    link_mbit: Option<f64>,
    results: Vec<SizeResult>,
}

fn endpoint_given(s: &SessionArgs) -> bool {
    !s.listen.is_empty() || !s.connect.is_empty()
}

/// The transports to measure: as given, else zenoh (and zenoh-tls with --tls).
fn transports(args: &Args) -> Vec<BenchTransport> {
    match (&args.transport[..], &args.session.tls) {
        ([], None) => vec![BenchTransport::Zenoh],
        ([], Some(_)) => vec![BenchTransport::Zenoh, BenchTransport::ZenohTls],
        (given, _) => given.to_vec(),
    }
}

/// The Zenoh session of `transport` for `role` (TLS and access control for zenoh-tls).
fn zenoh_options(
    transport: BenchTransport,
    session: &SessionArgs,
    role: Role,
) -> anyhow::Result<SessionOptions> {
    match transport {
        BenchTransport::ZenohTls => {
            if session.tls.is_none() {
                bail!(
                    "--transport zenoh-tls needs --tls DIR (the cluster made by `parallax keys`)"
                );
            }
            session.options_as(role, bench_grants)
        }
        _ => session.plain_options(),
    }
}

/// The echo side: serves until the measuring side goes away (TCP) or it is killed (Zenoh).
fn run_echo(args: &Args) -> anyhow::Result<()> {
    let [transport] = transports(args)[..] else {
        bail!("--echo serves one transport; got {:?}", transports(args));
    };
    match transport {
        BenchTransport::Tcp => {
            let stream = match (args.session.listen.first(), args.session.connect.first()) {
                (Some(l), _) => bench::tcp_accept(&socket_addr_of(l)?, CONNECT_TIMEOUT * 30)?,
                (None, Some(c)) => bench::tcp_connect(&socket_addr_of(c)?, CONNECT_TIMEOUT)?,
                (None, None) => bail!("--echo needs --listen or --connect"),
            };
            bench::tcp_echo(stream)?;
        }
        BenchTransport::Zenoh | BenchTransport::ZenohTls => {
            if !endpoint_given(&args.session) {
                bail!("--echo needs --listen or --connect");
            }
            // the echo is worker 1 of the cluster (host 1 measures)
            let session = zenoh_options(transport, &args.session, Role::Worker(1))?.open()?;
            let stop = Arc::new(AtomicBool::new(false));
            bench::zenoh_echo(&session, &args.session.keys(), || {
                stop.load(Ordering::Relaxed)
            })?;
        }
    }
    Ok(())
}

fn spawn_echo(
    transport: BenchTransport,
    session: &SessionArgs,
    connect: &str,
) -> anyhow::Result<Children> {
    let mut flags: Vec<std::ffi::OsString> = ["bench", "net", "--echo", "--transport"]
        .map(Into::into)
        .to_vec();
    flags.push(transport.as_str().into());
    flags.extend(session.child_flags(connect).into_iter().map(Into::into));
    let mut children = Children::default();
    children.spawn_parallax(&flags, "the echo process")?;
    Ok(children)
}

fn measure(
    transport: BenchTransport,
    args: &Args,
    options: &BenchOptions,
) -> anyhow::Result<Vec<SizeResult>> {
    let own_echo = !endpoint_given(&args.session);
    let mut session_args = args.session.clone();
    let protocol = if transport == BenchTransport::ZenohTls {
        "tls"
    } else {
        "tcp"
    };
    let local = format!("{protocol}/127.0.0.1:{}", free_loopback_port()?);
    if own_echo {
        session_args.listen.push(local.clone());
    }
    match transport {
        BenchTransport::Tcp => {
            let (stream, _echo) = match (session_args.listen.first(), session_args.connect.first())
            {
                (Some(l), _) => {
                    let echo = if own_echo {
                        Some(spawn_echo(transport, &args.session, &local)?)
                    } else {
                        None
                    };
                    (
                        bench::tcp_accept(&socket_addr_of(l)?, CONNECT_TIMEOUT * 30)?,
                        echo,
                    )
                }
                (None, Some(c)) => (
                    bench::tcp_connect(&socket_addr_of(c)?, CONNECT_TIMEOUT)?,
                    None,
                ),
                (None, None) => unreachable_endpoints()?,
            };
            Ok(bench::tcp_ping(stream, options)?)
        }
        BenchTransport::Zenoh | BenchTransport::ZenohTls => {
            let session = zenoh_options(transport, &session_args, Role::Host)?.open()?;
            let _echo = if own_echo {
                Some(spawn_echo(transport, &args.session, &local)?)
            } else {
                None
            };
            let results = bench::zenoh_ping(&session, &args.session.keys(), options)?;
            parallax_transport::close(session)?;
            Ok(results)
        }
    }
}

fn unreachable_endpoints<T>() -> anyhow::Result<T> {
    bail!("no endpoint: give --listen or --connect, or neither to start a local echo")
}

/// Figure 4 style: `parallax_lab::net_plot` draws it; the flag name is said here.
fn plot(
    path: &Path,
    title: &str,
    runs: &[TransportResults],
    link_mbit: Option<f64>,
) -> anyhow::Result<()> {
    let series: Vec<LatencySeries> = runs
        .iter()
        .map(|r| LatencySeries {
            transport: r.transport.to_string(),
            points: r.results.iter().map(|s| (s.bytes, s.median_us)).collect(),
        })
        .collect();
    write_net_plot(path, title, &series, link_mbit).context("--plot")
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    crate::out::prepare_optional_output("--plot", args.plot.as_deref())?;
    if args.echo {
        return run_echo(&args);
    }
    let transports = transports(&args);
    if transports.len() > 1 && endpoint_given(&args.session) {
        bail!("several transports can only be measured with local echoes (no --listen/--connect)");
    }
    if args.sizes.is_empty() {
        bail!("--sizes: give at least one size");
    }
    let options = BenchOptions {
        sizes_bytes: args.sizes.clone(),
        runs: args.runs,
        warmup: args.warmup,
        max_seconds_per_size: args.max_seconds_per_size,
        link_mbit_s: args.link_mbit,
    };
    options.validate().map_err(|e| match e {
        // The library names its fields; say them as the flags they came from.
        TransportError::InvalidOption { field, problem } => {
            let flag = match field {
                "sizes_bytes" => "--sizes",
                "runs" => "--runs",
                "warmup" => "--warmup",
                "max_seconds_per_size" => "--max-seconds-per-size",
                "link_mbit_s" => "--link-mbit",
                other => other,
            };
            anyhow::anyhow!("invalid argument: {flag} {problem}")
        }
        other => other.into(),
    })?;
    let mut all = Vec::new();
    for &t in &transports {
        let results =
            measure(t, &args, &options).with_context(|| format!("measuring {}", t.as_str()))?;
        outln!("{} one-way latency (round trip / 2):", t.as_str());
        outln!(
            "{:>10} {:>6} {:>12} {:>12} {:>12} {:>11}",
            "bytes",
            "runs",
            "min µs",
            "median µs",
            "max µs",
            "efficiency"
        );
        for r in &results {
            let eff = r
                .efficiency
                .map_or("-".to_string(), |e| format!("{:.1} %", e * 100.0));
            outln!(
                "{:>10} {:>6} {:>12.1} {:>12.1} {:>12.1} {:>11}",
                r.bytes,
                r.runs,
                r.min_us,
                r.median_us,
                r.max_us,
                eff
            );
        }
        all.push(TransportResults {
            transport: t.as_str(),
            link_mbit: args.link_mbit,
            results,
        });
    }
    if let Some(path) = &args.json {
        let text = match &all[..] {
            [one] => serde_json::to_string_pretty(one)?,
            many => serde_json::to_string_pretty(many)?,
        };
        crate::out::write_file(path, text.as_bytes())?;
        outln!("results -> {}", path.display());
    }
    if let Some(path) = &args.plot {
        plot(path, &args.title, &all, args.link_mbit)?;
        outln!("plot -> {}", path.display());
    }
    Ok(())
}
