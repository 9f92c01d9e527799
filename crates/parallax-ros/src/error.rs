//! Typed errors of the ROS layer; each names the bag, topic, message or file it is about.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RosError {
    #[error("cannot encode a message as CDR: {0}")]
    Encode(String),
    #[error("{what}: cannot decode the CDR message: {problem}")]
    Decode { what: String, problem: String },
    #[error("{what}: image encoding `{encoding}` is not supported (mono8, mono16, rgb8, bgr8, rgba8, bgra8; compressed: png, jpeg)")]
    Encoding { what: String, encoding: String },
    #[error("{what}: {problem}")]
    Image { what: String, problem: String },
    /// A message whose values Parallax cannot use (a pose that is not a rotation, a
    /// CameraInfo with binning).
    #[error("{what}: {problem}")]
    Invalid { what: String, problem: String },
    #[error("{what}: {source}")]
    Decompress {
        what: String,
        #[source]
        source: parallax_image::ImageError,
    },
    #[error(transparent)]
    Calibration(#[from] parallax_stereo::CalibError),
    #[error("{path}: {problem}")]
    Bag { path: PathBuf, problem: String },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
}
