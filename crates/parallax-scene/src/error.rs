use std::path::PathBuf;

/// Everything that can go wrong rendering, writing or loading a scene; each variant
/// names the file (and line or key) and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Image(#[from] parallax_image::ImageError),
    #[error(transparent)]
    Calibration(#[from] parallax_stereo::CalibError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Calib {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: {message}")]
    Json { path: PathBuf, message: String },
    #[error("{path}: missing {what}")]
    Missing { path: PathBuf, what: String },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("invalid scene parameter {name} = {value}: expected {expected}")]
    Param {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
}
