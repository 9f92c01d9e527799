//! Pre-processing flags shared by the commands that run the stereo engine on a pair
//! (`disparity`, `cloud`, `terrain`): decimation and rectification scaling.

use parallax_stereo::rectify::ALPHA_DEFAULT;

/// `--decimate` and `--alpha`.
#[derive(clap::Args, Clone, Debug)]
pub struct PreprocessArgs {
    /// Decimate the images (and the calibration) by 1, 2 or 4 before matching, as the
    /// paper made 160x120 and 80x60 from 320x240.
    #[arg(long, default_value_t = 1)]
    pub decimate: usize,
    /// Rectification scaling (-1 OpenCV default, 0 valid pixels only, 1 all pixels).
    #[arg(long, default_value_t = ALPHA_DEFAULT, allow_negative_numbers = true)]
    pub alpha: f64,
}
