//! `parallax-calib` owns stereo calibration from chessboard pairs: corner detection
//! ([`corners`], a saddle response + grid growing), sub-pixel refinement in the manner of
//! OpenCV's `cornerSubPix` ([`subpix`]), the board model and corner ordering ([`board`]),
//! the closed-form start from homographies ([`zhang`]), Levenberg-Marquardt refinement of
//! each camera and then of the rig ([`refine`], projecting through parallax-stereo's
//! distortion model so the rig it writes rectifies exactly in `parallax rectify`), and the
//! report of the result ([`report`]); [`views`] turns image pairs into the views used.

pub mod board;
pub mod corners;
mod error;
pub mod fimage;
pub mod refine;
pub mod report;
pub mod subpix;
pub mod views;
pub mod zhang;

pub use board::{object_points, BoardSize};
pub use corners::{find_chessboard, BoardCorners, DetectParams, NotFound};
pub use error::CalibrateError;
pub use refine::{calibrate_mono, calibrate_stereo, Camera, StereoSolution, ViewResiduals};
pub use subpix::{refine_corners, SubpixParams};
