//! Errors of the terrain-fidelity study: each names the scene (or the setting) and what
//! was expected. The messages are those `parallax fidelity` has always printed.

use std::path::PathBuf;

use crate::figure::FigureError;

/// What can go wrong studying a scene or drawing its figures.
#[derive(Debug, thiserror::Error)]
pub enum FidelityError {
    /// Decimating the pair or writing a map image failed.
    #[error(transparent)]
    Image(#[from] parallax_image::ImageError),
    /// The scene lacks something the study needs (a file, a pose, a matchable pair).
    #[error("{path}: missing {what}")]
    Missing { path: PathBuf, what: String },
    /// A request the scene cannot satisfy (a size that is no decimation of it).
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    /// Matcher or terrain-map options that their crate refused (`value` is its message).
    #[error("invalid scene parameter {name} = {value}: expected {expected}")]
    Setting {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    /// Drawing a figure failed.
    #[error(transparent)]
    Figure(#[from] FigureError),
}
