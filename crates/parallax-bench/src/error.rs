//! The one error type of `parallax-bench`; every variant that concerns a file names it.

use std::path::PathBuf;

/// Everything that can go wrong reading results, fitting them or writing a profile.
///
/// A variant either keeps its cause as the [`source`](std::error::Error::source) (and its
/// own message leaves it out) or has no source, so a chain printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Reading or writing the file failed; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not result JSON; serde_json's error (key, line and column) is the source.
    #[error("{path}: not a benchmark result JSON")]
    Parse {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    /// One entry of a result file (`at`, e.g. `results[2] (320x240 disparity)`) is refused;
    /// why is the source.
    #[error("{path}: {at}")]
    Entry {
        path: PathBuf,
        at: String,
        #[source]
        source: Box<BenchError>,
    },
    /// A size that is not `COLUMNSxROWS`, `/FACTOR` or `native`; the message is
    /// [`parallax_image::ImageError::Size`]'s.
    #[error(transparent)]
    Size(parallax_image::ImageError),
    #[error("{0}")]
    Fit(String),
    /// Serializing `what` failed; the serializer's error is the source.
    #[error("cannot encode {what}")]
    Encode {
        what: &'static str,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl BenchError {
    pub(crate) fn invalid(path: &std::path::Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}
