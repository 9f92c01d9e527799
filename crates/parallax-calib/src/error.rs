//! Typed errors of calibration.

use thiserror::Error;

/// Why a calibration could not be computed.
#[derive(Debug, Error)]
pub enum CalibrateError {
    /// Too few usable views for the model.
    #[error("{found} usable view(s); calibration needs at least {needed} views with the board found in both images")]
    TooFewViews { found: usize, needed: usize },
    /// The board specification is unusable.
    #[error("board {0}")]
    Board(String),
    /// The optimisation failed (a singular system, a non-finite parameter).
    #[error("calibration did not converge: {0}")]
    Solve(String),
    /// An image that cannot be read.
    #[error("{}: {message}", path.display())]
    Image {
        path: std::path::PathBuf,
        message: String,
    },
    /// The image sizes of the views differ.
    #[error("{name} is {width}x{height}, but {first} is {first_width}x{first_height}: every image of a calibration must have the same size")]
    ImageSize {
        name: String,
        width: usize,
        height: usize,
        first: String,
        first_width: usize,
        first_height: usize,
    },
}
