//! The one error type of `parallax-transport`.

use crate::wire::WireError;

/// Everything that can go wrong in a session, a benchmark or a distributed frame.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// Zenoh refused a configuration key or failed to open, declare or publish.
    #[error("zenoh: {context}: {message}")]
    Zenoh { context: String, message: String },
    /// An endpoint string is not of the form `tcp/ADDR:PORT`.
    #[error("endpoint `{endpoint}`: {reason} (expected tcp/ADDR:PORT, e.g. tcp/127.0.0.1:7447)")]
    Endpoint { endpoint: String, reason: String },
    /// A `KEY=VALUE` zenoh configuration override could not be applied.
    #[error("zenoh config `{key}` = `{value}`: {reason}")]
    Config {
        key: String,
        value: String,
        reason: String,
    },
    /// A socket operation of the raw-TCP baseline failed.
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    /// A message could not be decoded (callers that receive from the network count and drop
    /// these; this variant is only returned where a caller asked to decode one message).
    #[error(transparent)]
    Wire(#[from] WireError),
    /// The matcher rejected the parameters or the pair.
    #[error("matcher: {0}")]
    Match(#[from] parallax_matcher::MatchError),
    /// Something did not happen in time.
    #[error("timed out after {waited_ms} ms waiting for {what}")]
    Timeout { what: String, waited_ms: u64 },
    /// The caller asked for something inconsistent.
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// A field of an options struct (e.g. [`crate::bench::BenchOptions`]) is out of range:
    /// `field` is its name, `problem` its value and what is expected (a CLI maps the field
    /// to its flag).
    #[error("invalid argument: {field} {problem}")]
    InvalidOption {
        field: &'static str,
        problem: String,
    },
}

impl TransportError {
    /// Wraps a zenoh error with what was being done.
    pub(crate) fn zenoh(context: impl Into<String>, err: impl std::fmt::Display) -> Self {
        Self::Zenoh {
            context: context.into(),
            message: err.to_string(),
        }
    }

    /// Wraps an I/O error with what was being done.
    pub(crate) fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            context: context.into(),
            source,
        }
    }
}
