//! Zenoh session flags shared by `distributed`, `worker` and `bench net` (one session per
//! process; endpoints are explicit).

use parallax_transport::keys::DEFAULT_KEY_PREFIX;
use parallax_transport::session::parse_override;
use parallax_transport::{Keys, Mode, SessionOptions};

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
        for endpoint in options.exposed_endpoints() {
            eprintln!(
                "warning: listening on {endpoint}: the link is unauthenticated and unencrypted — any host that reaches it can read the pairs and send bands (see the threat model in crates/parallax-transport/README.md)"
            );
        }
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
