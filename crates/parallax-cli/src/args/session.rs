//! Zenoh session flags shared by `distributed`, `worker` and `bench net` (one session per
//! process; endpoints are explicit).

use std::path::PathBuf;

use parallax_transport::keys::DEFAULT_KEY_PREFIX;
use parallax_transport::secure::Grant;
use parallax_transport::session::parse_override;
use parallax_transport::{Identity, Keys, Mode, Role, SecureOptions, SessionOptions};

/// Zenoh session flags (one session per process; endpoints are explicit).
#[derive(clap::Args, Clone, Debug)]
pub struct SessionArgs {
    /// Endpoint to listen on, tcp/ADDR:PORT, or tls/ADDR:PORT with --tls (repeatable).
    #[arg(long, value_name = "tcp/ADDR:PORT")]
    pub listen: Vec<String>,
    /// Endpoint to connect to, tcp/ADDR:PORT, or tls/ADDR:PORT with --tls (repeatable): a
    /// peer, or a router in client mode.
    #[arg(long, value_name = "tcp/ADDR:PORT")]
    pub connect: Vec<String>,
    /// Secure mode: TLS with mutual certificates and Zenoh access control, from the cluster
    /// folder made by `parallax keys` (this process uses its own role's certificate: host.pem,
    /// or worker-K.pem for `--id K`). Every endpoint must then be tls/ADDR:PORT; a tcp/ one is
    /// an error.
    #[arg(long, value_name = "DIR")]
    pub tls: Option<PathBuf>,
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
    /// The session of `role`: with `--tls`, its certificate from the folder and access control
    /// that allows `grants` (of this prefix's keys) only.
    pub fn options_as(
        &self,
        role: Role,
        grants: impl FnOnce(&Keys) -> Vec<Grant>,
    ) -> anyhow::Result<SessionOptions> {
        let secure = match &self.tls {
            Some(dir) => Some(SecureOptions {
                identity: Identity::load(dir, role)
                    .map_err(parallax_transport::TransportError::from)?,
                grants: grants(&self.keys()),
            }),
            None => None,
        };
        self.build(secure)
    }

    /// A plain session whether or not `--tls` was given (`bench net`'s zenoh and tcp).
    pub fn plain_options(&self) -> anyhow::Result<SessionOptions> {
        self.build(None)
    }

    fn build(&self, tls: Option<SecureOptions>) -> anyhow::Result<SessionOptions> {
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
            tls,
        };
        options.settings()?; // validates endpoints early, with a clear message
        for endpoint in options.exposed_endpoints() {
            eprintln!(
                "warning: listening on {endpoint}: the link is unauthenticated and unencrypted — any host that reaches it can read the pairs and send bands (use --tls DIR; see the threat model in crates/parallax-transport/README.md)"
            );
        }
        Ok(options)
    }

    /// `tls` with `--tls`, else `tcp`: the protocol of the endpoints this process picks.
    pub fn protocol(&self) -> &'static str {
        if self.tls.is_some() {
            "tls"
        } else {
            "tcp"
        }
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
        if let Some(dir) = &self.tls {
            f.push("--tls".into());
            f.push(dir.display().to_string());
        }
        f
    }
}
