//! The one error type of `parallax-transport`.

use crate::wire::WireError;

/// Everything that can go wrong in a session, a benchmark or a distributed frame.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// Zenoh failed to open, declare, publish or receive; zenoh's error is the source.
    #[error("zenoh: {context}")]
    Zenoh {
        context: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An endpoint string is not of the form `tcp/ADDR:PORT`.
    #[error("endpoint `{endpoint}`: {reason} (expected tcp/ADDR:PORT, e.g. tcp/127.0.0.1:7447)")]
    Endpoint { endpoint: String, reason: String },
    /// Zenoh refused a configuration key or its value; zenoh's error is the source.
    #[error("zenoh config `{key}` = `{value}`")]
    Config {
        key: String,
        value: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A zenoh configuration override that is not `KEY=VALUE` (`text` is all of it).
    #[error("zenoh config `{text}` = ``: expected KEY=VALUE with a JSON5 value")]
    Override { text: String },
    /// A socket operation of the raw-TCP baseline failed; the OS error is the source.
    #[error("{context}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    /// A message could not be decoded (callers that receive from the network count and drop
    /// these; this variant is only returned where a caller asked to decode one message).
    #[error(transparent)]
    Wire(#[from] WireError),
    /// The matcher rejected the parameters or the pair; its error is the source.
    #[error("matcher")]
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
    /// Wraps a zenoh error (zenoh's errors are boxed) with what was being done.
    pub(crate) fn zenoh(
        context: impl Into<String>,
        err: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        Self::Zenoh {
            context: context.into(),
            source: err.into(),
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

/// `error` and its sources joined by `: `, as the CLI prints an error: for the messages this
/// crate prints itself (a worker refusing a frame keeps serving).
pub(crate) fn with_causes(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_printed_once() {
        let io = TransportError::io(
            "binding 127.0.0.1:1",
            std::io::Error::new(std::io::ErrorKind::AddrInUse, "address in use"),
        );
        assert_eq!(io.to_string(), "binding 127.0.0.1:1");
        assert_eq!(with_causes(&io), "binding 127.0.0.1:1: address in use");
        let z = TransportError::zenoh("publishing on k", "link closed");
        assert_eq!(with_causes(&z), "zenoh: publishing on k: link closed");
        let m = TransportError::from(parallax_matcher::MatchError::Rows {
            start: 2,
            end: 9,
            height: 4,
        });
        assert_eq!(
            with_causes(&m),
            "matcher: rows 2..9 are outside the image height 4"
        );
    }
}
