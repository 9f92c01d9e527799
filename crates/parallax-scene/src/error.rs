use std::path::PathBuf;

/// Everything that can go wrong rendering, writing or loading a scene; each variant
/// names the file (and line or key) and what was expected. A variant either keeps its
/// cause as the [`source`](std::error::Error::source) (and its own message leaves it out)
/// or has no source, so a chain printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Image(#[from] parallax_image::ImageError),
    #[error(transparent)]
    Calibration(#[from] parallax_stereo::CalibError),
    /// A robot pose of a drive the trajectory format cannot hold.
    #[error(transparent)]
    Geometry(#[from] parallax_geometry::GeometryError),
    /// Reading or writing the file failed; the OS error is the source.
    #[error("{path}")]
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
    /// A JSON file could not be read or written; serde_json's error is the source.
    #[error("{path}")]
    Serde {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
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
