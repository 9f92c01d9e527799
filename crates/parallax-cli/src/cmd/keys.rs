//! `parallax keys`: the certificates of a small cluster for the secure mode (`--tls DIR`):
//! a CA, host 1's certificate and one per worker (`parallax_transport::certs`).

use std::path::PathBuf;

use parallax_transport::certs::{self, ClusterSpec, DEFAULT_SANS, DEFAULT_VALID_DAYS};

/// Arguments of `parallax keys`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder to write the cluster's files to (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of worker certificates (worker-1 .. worker-N).
    #[arg(long)]
    pub workers: u64,
    /// Extra name or IP address every certificate is valid for (repeatable), e.g. the
    /// address host 1 listens on beyond loopback (localhost, 127.0.0.1 and ::1 always are).
    #[arg(long, value_name = "NAME|IP")]
    pub san: Vec<String>,
    /// Validity of the certificates, days.
    #[arg(long, default_value_t = DEFAULT_VALID_DAYS)]
    pub days: u32,
    /// Replace the keys of a folder that already holds a cluster's.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = ClusterSpec {
        workers: args.workers,
        extra_sans: args.san.clone(),
        valid_days: args.days,
    };
    let files = certs::write_cluster(&args.out, &spec, args.force)?;
    let mut names: Vec<String> = DEFAULT_SANS.iter().map(|s| s.to_string()).collect();
    names.extend(args.san.iter().cloned());
    outln!(
        "cluster CA and {} certificates (host + {} workers), valid {} days for {}:",
        args.workers + 1,
        args.workers,
        args.days,
        names.join(", ")
    );
    for f in &files {
        outln!("  {}", f.display());
    }
    outln!(
        "give each machine ca.pem and only its own .pem/.key (host.* to host 1, worker-K.* to worker K); the CA's private key is not kept"
    );
    Ok(())
}
