//! The one error type of `parallax-transport`.

use crate::wire::WireError;

/// Everything that can go wrong in a session, a benchmark or a distributed frame.
///
/// A variant either keeps its cause as the [`source`](std::error::Error::source) (and its
/// own message leaves it out) or prints it in its message (and has no source), so a chain
/// printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// Zenoh failed to open, declare, publish or receive. Zenoh's message is kept as text,
    /// not as a source: zenoh's errors print their own cause (" - Caused by ...") and return
    /// it as their source too, so a chain would show it twice.
    #[error("zenoh: {context}: {message}")]
    Zenoh { context: String, message: String },
    /// An endpoint string is not of the form `tcp/ADDR:PORT` (or `tls/ADDR:PORT` with `--tls`).
    #[error("endpoint `{endpoint}`: {reason} (expected tcp/ADDR:PORT, e.g. tcp/127.0.0.1:7447, or tls/ADDR:PORT with --tls)")]
    Endpoint { endpoint: String, reason: String },
    /// Zenoh refused a configuration key or its value (zenoh's message kept as text, as for
    /// `Zenoh`).
    #[error("zenoh config `{key}` = `{value}`: {message}")]
    Config {
        key: String,
        value: String,
        message: String,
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
    /// The cluster's certificates could not be made or found; that error is the source.
    #[error("TLS certificates")]
    Certs(#[from] crate::certs::CertError),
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
    /// Wraps a zenoh error with what was being done (its message, which includes its
    /// cause, becomes text).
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
        // Zenoh's errors print their cause and return it as their source too.
        #[derive(Debug)]
        struct SelfCaused(std::io::Error);
        impl std::fmt::Display for SelfCaused {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "cannot listen - Caused by {}", self.0)
            }
        }
        impl std::error::Error for SelfCaused {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let inner = || std::io::Error::new(std::io::ErrorKind::AddrInUse, "address in use");
        let z = TransportError::zenoh("opening", SelfCaused(inner()));
        assert_eq!(
            with_causes(&z),
            "zenoh: opening: cannot listen - Caused by address in use"
        );
        let c = TransportError::Config {
            key: "mode".into(),
            value: "x".into(),
            message: SelfCaused(inner()).to_string(),
        };
        assert_eq!(
            with_causes(&c),
            "zenoh config `mode` = `x`: cannot listen - Caused by address in use"
        );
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
