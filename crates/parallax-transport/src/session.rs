//! Zenoh sessions: one per process, explicit endpoints, multicast scouting off by default.
//!
//! [`SessionOptions`] is what the CLI flags (`--listen`, `--connect`, `--mode`, `--zenoh-config`)
//! fill in; [`SessionOptions::to_config`] turns it into a `zenoh::Config` with the settings
//! that frames need (see `shared/ZENOH.md`): blocking congestion control may wait for a long
//! transfer without closing the transport, and the batching/buffer settings tuned in
//! `docs/network-results.md`.

use zenoh::qos::CongestionControl;
use zenoh::Wait;

use crate::error::TransportError;
use crate::secure::SecureOptions;

/// How long a blocked, non-droppable message may wait before Zenoh closes the transport, µs.
/// The default (5 s) closes the link while a 10 MB message crosses a 10 Mbit/s link (8.5 s).
pub const BLOCK_WAIT_BEFORE_CLOSE_US: u64 = 60_000_000;

/// Receive buffer per link, bytes (default 65 535). Larger lets the receiver drain a burst of
/// fragments of a large message with fewer reads.
pub const RX_BUFFER_SIZE_BYTES: u64 = 16 * 1024 * 1024;

/// Batches queued per priority before a publisher blocks (Zenoh allows 1..=16, default 2).
/// A 1 MB message is 16 fragments of 64 KB: with 16 slots the publisher hands them all over
/// at once instead of waiting for the link task after every two.
pub const TX_QUEUE_DATA_BATCHES: u64 = 16;

/// Zenoh node role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Peers talk to each other directly (the default).
    #[default]
    Peer,
    /// Clients talk through a router (`zenohd`, or a Parallax process in router mode).
    Client,
    /// This process routes for clients.
    Router,
}

impl Mode {
    /// Zenoh's name of the mode.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            other => Err(format!(
                "unknown mode `{other}` (expected peer, client or router)"
            )),
        }
    }
}

/// Everything needed to open the process's one Zenoh session.
#[derive(Clone, Debug, Default)]
pub struct SessionOptions {
    pub mode: Mode,
    /// Endpoints to listen on, `tcp/ADDR:PORT` (`tls/ADDR:PORT` with [`Self::tls`]).
    pub listen: Vec<String>,
    /// Endpoints to connect to, `tcp/ADDR:PORT` (`tls/ADDR:PORT` with [`Self::tls`]).
    pub connect: Vec<String>,
    /// Multicast scouting (off unless asked for: endpoints are explicit).
    pub multicast_scouting: bool,
    /// Use Zenoh's stock transport settings instead of the tuned ones (for measurements).
    pub stock_tuning: bool,
    /// Raw `key=json5` overrides applied last (e.g. `transport/link/tx/queue/batching/enabled=false`).
    pub overrides: Vec<(String, String)>,
    /// The secure mode (`--tls DIR`): TLS links with mutual certificates and access control;
    /// every endpoint must then be `tls/…` (a `tcp/…` one is refused, not rewritten).
    pub tls: Option<SecureOptions>,
}

/// The link protocols an endpoint may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// Plain TCP: no authentication, no encryption.
    Tcp,
    /// TLS over TCP (`--tls DIR`).
    Tls,
}

impl Protocol {
    pub fn as_str(self) -> &'static str {
        match self {
            Protocol::Tcp => "tcp",
            Protocol::Tls => "tls",
        }
    }
}

/// Checks that `endpoint` is `tcp/ADDR:PORT` or `tls/ADDR:PORT` (an optional `#…` suffix
/// carries link options) and returns its protocol.
pub fn validate_endpoint(endpoint: &str) -> Result<Protocol, TransportError> {
    let bad = |reason: &str| TransportError::Endpoint {
        endpoint: endpoint.to_string(),
        reason: reason.to_string(),
    };
    let (proto, rest) = endpoint.split_once('/').ok_or_else(|| bad("no protocol"))?;
    let protocol = match proto {
        "tcp" => Protocol::Tcp,
        "tls" => Protocol::Tls,
        _ => return Err(bad("only the tcp and tls protocols are built in")),
    };
    let addr = rest.split('#').next().unwrap_or(rest);
    let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("no port"))?;
    if host.is_empty() {
        return Err(bad("no address"));
    }
    port.parse::<u16>()
        .map_err(|_| bad("port is not a number in 0..=65535"))?;
    Ok(protocol)
}

/// [`validate_endpoint`], and the protocol must be `expected`: with `--tls` every endpoint is
/// `tls/…` (a plain `tcp/…` one would be an unauthenticated way in), without it none is.
pub fn validate_endpoint_for(endpoint: &str, expected: Protocol) -> Result<(), TransportError> {
    let found = validate_endpoint(endpoint)?;
    if found == expected {
        return Ok(());
    }
    Err(TransportError::Endpoint {
        endpoint: endpoint.to_string(),
        reason: match expected {
            Protocol::Tls => {
                "with --tls every endpoint must be tls/ADDR:PORT (plain tcp is unauthenticated)"
                    .into()
            }
            Protocol::Tcp => "a tls endpoint needs --tls DIR (the cluster's certificates)".into(),
        },
    })
}

/// The `ADDR:PORT` part of a `tcp/ADDR:PORT` endpoint (for the raw-TCP baseline).
pub fn socket_addr_of(endpoint: &str) -> Result<String, TransportError> {
    validate_endpoint_for(endpoint, Protocol::Tcp)?;
    let rest = endpoint.split_once('/').map(|(_, r)| r).unwrap_or(endpoint);
    Ok(rest.split('#').next().unwrap_or(rest).to_string())
}

/// Parses `KEY=VALUE` (VALUE is JSON5, e.g. `true`, `65535`, `"peer"`).
pub fn parse_override(text: &str) -> Result<(String, String), TransportError> {
    match text.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(TransportError::Override {
            text: text.to_string(),
        }),
    }
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

impl SessionOptions {
    /// A peer listening on `endpoint`.
    pub fn peer_listening(endpoint: impl Into<String>) -> Self {
        Self {
            listen: vec![endpoint.into()],
            ..Self::default()
        }
    }

    /// A peer connecting to `endpoint`.
    pub fn peer_connecting(endpoint: impl Into<String>) -> Self {
        Self {
            connect: vec![endpoint.into()],
            ..Self::default()
        }
    }

    /// The protocol every endpoint must name: `tls` in the secure mode, else `tcp`.
    pub fn protocol(&self) -> Protocol {
        if self.tls.is_some() {
            Protocol::Tls
        } else {
            Protocol::Tcp
        }
    }

    /// The settings as `(key, json5)` pairs, in the order they are applied.
    pub fn settings(&self) -> Result<Vec<(String, String)>, TransportError> {
        for e in self.listen.iter().chain(&self.connect) {
            validate_endpoint_for(e, self.protocol())?;
        }
        let mut kv = vec![
            ("mode".to_string(), format!("{:?}", self.mode.as_str())),
            ("listen/endpoints".to_string(), json_list(&self.listen)),
            ("connect/endpoints".to_string(), json_list(&self.connect)),
            (
                "scouting/multicast/enabled".to_string(),
                self.multicast_scouting.to_string(),
            ),
            (
                "transport/link/tx/queue/congestion_control/block/wait_before_close".to_string(),
                BLOCK_WAIT_BEFORE_CLOSE_US.to_string(),
            ),
        ];
        if !self.stock_tuning {
            kv.push((
                "transport/link/rx/buffer_size".to_string(),
                RX_BUFFER_SIZE_BYTES.to_string(),
            ));
            kv.push((
                "transport/link/tx/queue/size/data".to_string(),
                TX_QUEUE_DATA_BATCHES.to_string(),
            ));
        }
        if let Some(secure) = &self.tls {
            kv.extend(secure.settings()?);
        }
        kv.extend(self.overrides.iter().cloned());
        Ok(kv)
    }

    /// The Zenoh configuration of these options.
    pub fn to_config(&self) -> Result<zenoh::Config, TransportError> {
        let mut config = zenoh::Config::default();
        for (key, value) in self.settings()? {
            config
                .insert_json5(&key, &value)
                .map_err(|e| TransportError::Config {
                    key: key.clone(),
                    value: value.clone(),
                    message: e.to_string(),
                })?;
        }
        Ok(config)
    }

    /// The endpoints this session listens on beyond the loopback interface without TLS:
    /// there, any host on the network can read the pairs and send bands (none in the secure
    /// mode).
    pub fn exposed_endpoints(&self) -> Vec<String> {
        if self.tls.is_some() {
            return Vec::new();
        }
        self.listen
            .iter()
            .filter(|e| {
                let addr = socket_addr_of(e).unwrap_or_default();
                let host = addr.rsplit_once(':').map_or(addr.as_str(), |(h, _)| h);
                let host = host.trim_start_matches('[').trim_end_matches(']');
                !(host == "localhost"
                    || host
                        .parse::<std::net::IpAddr>()
                        .is_ok_and(|ip| ip.is_loopback()))
            })
            .cloned()
            .collect()
    }

    /// Opens the session (one per process).
    pub fn open(&self) -> Result<zenoh::Session, TransportError> {
        let config = self.to_config()?;
        zenoh::open(config).wait().map_err(|e| {
            TransportError::zenoh(
                format!(
                    "opening a {} session (listen {:?}, connect {:?})",
                    self.mode.as_str(),
                    self.listen,
                    self.connect
                ),
                e,
            )
        })
    }
}

/// Closes a session (its liveliness tokens vanish at once for the other side).
pub fn close(session: zenoh::Session) -> Result<(), TransportError> {
    session
        .close()
        .wait()
        .map_err(|e| TransportError::zenoh("closing the session", e))
}

/// A publisher on `key` as every message of this crate is sent: blocking (never dropped
/// under congestion) and express (not batched). `what` names it in the error.
pub(crate) fn express_publisher(
    session: &zenoh::Session,
    key: String,
    what: &str,
) -> Result<zenoh::pubsub::Publisher<'static>, TransportError> {
    session
        .declare_publisher(key)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(|e| TransportError::zenoh(format!("declaring {what}"), e))
}

/// Publishes one message on `key`, blocking and express as [`express_publisher`]'s.
pub(crate) fn express_put(
    session: &zenoh::Session,
    key: &str,
    message: Vec<u8>,
) -> Result<(), TransportError> {
    session
        .put(key, message)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(|e| TransportError::zenoh(format!("publishing on {key}"), e))
}

#[cfg(test)]
mod exposure_tests {
    use super::*;

    #[test]
    fn only_non_loopback_listeners_are_exposed() {
        let mut o = SessionOptions::peer_listening("tcp/127.0.0.1:7447");
        o.listen.push("tcp/[::1]:7448".into());
        o.listen.push("tcp/localhost:7449".into());
        assert!(o.exposed_endpoints().is_empty());
        o.listen.push("tcp/0.0.0.0:7450".into());
        o.listen.push("tcp/192.168.1.5:7451".into());
        assert_eq!(o.exposed_endpoints().len(), 2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_validated() {
        assert!(validate_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(validate_endpoint("tcp/[::1]:7447#so_sndbuf=65000").is_ok());
        assert!(validate_endpoint("udp/127.0.0.1:7447").is_err());
        assert_eq!(
            validate_endpoint("tls/127.0.0.1:7447").unwrap(),
            Protocol::Tls
        );
        assert!(validate_endpoint_for("tls/127.0.0.1:7447", Protocol::Tcp).is_err());
        assert!(validate_endpoint_for("tcp/127.0.0.1:7447", Protocol::Tls).is_err());
        assert!(socket_addr_of("tls/127.0.0.1:7447").is_err());
        assert!(validate_endpoint("tcp/127.0.0.1").is_err());
        assert!(validate_endpoint("tcp/:7447").is_err());
        assert!(validate_endpoint("127.0.0.1:7447").is_err());
        assert_eq!(
            socket_addr_of("tcp/10.0.0.1:99#x=1").unwrap(),
            "10.0.0.1:99"
        );
    }

    #[test]
    fn config_accepts_defaults_and_rejects_bad_overrides() {
        let mut o = SessionOptions::peer_listening("tcp/127.0.0.1:0");
        assert!(o.to_config().is_ok());
        o.overrides
            .push(parse_override("transport/no/such/key=1").unwrap());
        assert!(matches!(o.to_config(), Err(TransportError::Config { .. })));
        assert!(parse_override("novalue").is_err());
    }
}
