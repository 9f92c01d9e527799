//! `parallax worker`: host 2..N of distributed stereo (paper Figure 1). Waits for pairs on
//! Zenoh, computes the rows host 1 assigned it and publishes its band.

use anyhow::{bail, Context};
use parallax_transport::secure::stereo_grants;
use parallax_transport::{Role, ServeOutcome, Worker, WorkerFault, WorkerOptions};

use crate::args::pair_input::PairInputArgs;
use crate::args::session::SessionArgs;
use crate::spawn::flush_stdout;

/// What a worker does when its injected fault fires (tests of host 1's recovery).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultAction {
    /// Exit at once (status 3), as a crashed process would.
    Exit,
    /// Stay connected but never answer again, as a hung process would.
    Stall,
}

/// Exit status of a worker whose injected fault made it exit.
const FAULT_EXIT_STATUS: i32 = 3;

/// Arguments of `parallax worker`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub session: SessionArgs,
    /// Matcher threads of this worker (0 = all cores). Results do not depend on it.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Worker id, unique among host 1's workers (default: from the process id and clock).
    /// With --tls it is required and picks the certificate (DIR/worker-ID.pem): only worker ID
    /// may publish worker ID's bands.
    #[arg(long)]
    pub id: Option<u64>,
    /// Hold the pair given by the input flags below and compute on it when host 1 sends
    /// triggers (`parallax distributed --pair-at-workers`): the paper's Figure 1, where every
    /// host receives the pair from the cameras. Pairs that carry pixels are served as usual.
    #[arg(long)]
    pub local_pair: bool,
    #[command(flatten, next_help_heading = "Local pair (with --local-pair)")]
    pub input: PairInputArgs,
    /// Test hook: after serving this many frames, on the next assigned pair apply --fault-action.
    #[arg(long, hide = true)]
    pub fault_after_frames: Option<u64>,
    /// Test hook: what the fault does.
    #[arg(long, hide = true, value_enum, default_value_t = FaultAction::Exit)]
    pub fault_action: FaultAction,
}

fn default_id() -> u64 {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    (u64::from(std::process::id()) << 20) ^ u64::from(nanos >> 10)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let id = match (args.id, &args.session.tls) {
        (Some(id), _) => id,
        (None, None) => default_id(),
        (None, Some(dir)) => bail!(
            "--tls {}: give --id K, the worker whose certificate (worker-K.pem) this process uses",
            dir.display()
        ),
    };
    let role = Role::Worker(id);
    let options = args
        .session
        .options_as(role, |keys| stereo_grants(keys, role))?;
    let session = options
        .open()
        .context("cannot open the worker's Zenoh session")?;
    let local_pair = if args.local_pair {
        let (name, left, right) = args
            .input
            .load()
            .context("loading the worker's local pair")?;
        outln!(
            "worker {id}: holds {name} ({}x{}, digest {:08x})",
            left.width(),
            left.height(),
            parallax_transport::wire::pair_digest(&left, &right)
        );
        Some((left, right))
    } else {
        None
    };
    let mut worker = Worker::start(
        &session,
        WorkerOptions {
            id,
            threads: args.threads,
            keys: args.session.keys(),
            fault: args.fault_after_frames.map(WorkerFault::StopAfterFrames),
            local_pair,
        },
    )?;
    outln!(
        "worker {id}: ready (mode {}, {}, listen {:?}, connect {:?}, {} thread(s))",
        options.mode.as_str(),
        if options.tls.is_some() {
            "TLS"
        } else {
            "plain TCP"
        },
        options.listen,
        options.connect,
        args.threads
    );
    flush_stdout();
    match worker.serve(|| false)? {
        ServeOutcome::Stopped => {}
        ServeOutcome::Faulted { frame_id } => match args.fault_action {
            FaultAction::Exit => {
                outln!("worker {id}: fault: exiting at frame {frame_id}");
                flush_stdout();
                std::process::exit(FAULT_EXIT_STATUS);
            }
            FaultAction::Stall => {
                outln!("worker {id}: fault: stalled at frame {frame_id}");
                flush_stdout();
                loop {
                    std::thread::sleep(std::time::Duration::from_secs(3600));
                }
            }
        },
    }
    let stats = worker.stats();
    drop(worker);
    parallax_transport::close(session)?;
    outln!("worker {id}: served {} frames", stats.frames_served);
    Ok(())
}
