//! The one error type of `parallax-bench`; every variant that concerns a file names it.

use std::path::PathBuf;

/// Everything that can go wrong reading results, fitting them or writing a profile.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a benchmark result JSON: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("size {text:?} is not COLUMNSxROWS (e.g. 320x240) or `native`")]
    Size { text: String },
    #[error("{0}")]
    Fit(String),
    #[error("cannot encode {what}: {message}")]
    Encode { what: &'static str, message: String },
}

impl BenchError {
    pub(crate) fn invalid(path: &std::path::Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}
