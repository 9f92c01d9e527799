//! `parallax-transport` owns distributed stereo over Zenoh (the paper's Figure 1) and the
//! network benchmark (its Figure 4): sessions with explicit endpoints ([`session`]), the
//! versioned, checksummed message format ([`wire`]), host 1 ([`host`]) and the workers
//! ([`worker`]), row bands ([`bands`]: the matcher's split and the seam pass), and ping-pong
//! latency over Zenoh and raw TCP ([`bench`](mod@bench)), and the secure mode: a cluster's
//! certificates ([`certs`]) and Zenoh's TLS with mutual certificates and access control
//! ([`secure`]). The built-in textured pair is `parallax_scene::texture`.
//!
//! Files import downwards only: `host` → {`bands`, `keys`, `wire`, `error`}, `worker` →
//! {`keys`, `wire`, `error`}, `bench` → {`keys`, `error`}, `session` → {`secure`, `error`}, `secure` → {`certs`,
//! `keys`, `error`}, `error` → {`wire`, `certs`}.

pub mod bands;
pub mod bench;
pub mod certs;
pub mod error;
pub mod host;
pub mod keys;
pub mod secure;
pub mod session;
pub mod wire;
pub mod worker;

pub use bands::{finish_merged, split_rows};
pub use certs::{ClusterSpec, Identity, Role};
pub use error::TransportError;
pub use host::{BandReport, FrameOutcome, Host, HostOptions};
pub use keys::Keys;
pub use secure::SecureOptions;
pub use session::{close, Mode, Protocol, SessionOptions};
pub use worker::{ServeOutcome, Worker, WorkerFault, WorkerOptions, WorkerStats};
/// The session type (re-exported so that users need not depend on `zenoh`).
pub use zenoh::Session;
