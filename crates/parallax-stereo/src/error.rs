//! The crate's error types: [`CalibError`] for calibration files (always names the file),
//! [`StereoError`] for everything else the engine does.

use std::path::PathBuf;

use parallax_image::ImageError;
use parallax_matcher::MatchError;

/// A calibration file could not be used. Every variant names the file.
///
/// A variant either keeps its cause as the [`source`](std::error::Error::source) (and its
/// own message leaves it out) or has no source, so a chain printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// Reading the file failed; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a calibration format Parallax knows ({hint})")]
    UnknownFormat { path: PathBuf, hint: String },
    #[error("{path}: missing key `{key}`")]
    MissingKey { path: PathBuf, key: String },
    #[error("{path}: key `{key}`: {message}")]
    BadValue {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("{path}: line {line}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The YAML parser refused the file; its error (with byte, line and column) is the source.
    #[error("{path}: line {line}")]
    Yaml {
        path: PathBuf,
        line: usize,
        #[source]
        source: yaml_rust2::ScanError,
    },
    /// The value of `key` on `line` is not a number; the parse error is the source.
    #[error("{path}: line {line}: {key}")]
    Number {
        path: PathBuf,
        line: usize,
        key: String,
        #[source]
        source: std::num::ParseFloatError,
    },
    /// The calibration could not be written as TOML; the serializer's error is the source.
    #[error("{path}")]
    Encode {
        path: PathBuf,
        #[source]
        source: toml::ser::Error,
    },
    #[error(
        "{path}: matrix `{key}` is not valid (singular, not finite, or not of its kind): {message}"
    )]
    Singular {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl CalibError {
    pub(crate) fn missing(path: &std::path::Path, key: impl Into<String>) -> Self {
        Self::MissingKey {
            path: path.to_path_buf(),
            key: key.into(),
        }
    }

    pub(crate) fn bad(
        path: &std::path::Path,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::BadValue {
            path: path.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }

    pub(crate) fn invalid(path: &std::path::Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

/// Everything else that can go wrong in sources, rectification, point clouds and the engine.
#[derive(Debug, thiserror::Error)]
pub enum StereoError {
    #[error(transparent)]
    Calib(#[from] CalibError),
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A camera pose the frames cannot represent.
    #[error(transparent)]
    Geometry(#[from] parallax_geometry::GeometryError),
    /// The matcher refused its parameters or the pair; its error is the source.
    #[error("matcher")]
    Match(#[from] MatchError),
    #[error("left image {left} is {lw}x{lh} but right image {right} is {rw}x{rh}")]
    PairSize {
        left: String,
        right: String,
        lw: usize,
        lh: usize,
        rw: usize,
        rh: usize,
    },
    #[error("calibration {calib} is for {cw}x{ch} images but {image} is {iw}x{ih}")]
    CalibSize {
        calib: String,
        image: String,
        cw: usize,
        ch: usize,
        iw: usize,
        ih: usize,
    },
    #[error("disparity range [{min}, {max}) does not fit an image {width} px wide")]
    DisparityRange { min: i64, max: i64, width: usize },
    #[error("rectification: {0}")]
    Rectify(String),
    #[error("calibration {0} has no rectified geometry (focal length, baseline); rectify first or give a rectified calibration")]
    NoGeometry(String),
    #[error("{path}: {message}")]
    Dataset { path: PathBuf, message: String },
    #[error("{path}: PLY: {message}")]
    Ply { path: PathBuf, message: String },
    /// Reading or writing the file failed; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("invalid parameter {name} = {value}: {allowed}")]
    Param {
        name: &'static str,
        value: String,
        allowed: String,
    },
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_matcher_error_is_the_source_not_part_of_the_message() {
        let err = StereoError::from(MatchError::Rows {
            start: 0,
            end: 5,
            height: 3,
        });
        assert_eq!(err.to_string(), "matcher");
        let cause = err.source().map(ToString::to_string);
        assert_eq!(
            cause.as_deref(),
            Some("rows 0..5 are outside the image height 3")
        );
    }
}
