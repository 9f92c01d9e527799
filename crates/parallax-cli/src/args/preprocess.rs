//! Pre-processing flags: `--alpha` (rectification scaling) for every command that
//! rectifies (`rectify`, `disparity`, `cloud`, `terrain`, `distributed`, `worker`), and
//! `--decimate` with it for the commands that run the stereo engine on a pair.

use parallax_stereo::rectify::ALPHA_DEFAULT;

/// `--alpha`.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct AlphaArgs {
    /// Rectification scaling (-1 OpenCV default, 0 valid pixels only, 1 all pixels).
    #[arg(long, default_value_t = ALPHA_DEFAULT, allow_negative_numbers = true)]
    pub alpha: f64,
}

/// `--decimate` and `--alpha`.
#[derive(clap::Args, Clone, Debug)]
pub struct PreprocessArgs {
    /// Decimate the images (and the calibration) by 1, 2 or 4 before matching, as the
    /// paper made 160x120 and 80x60 from 320x240.
    #[arg(long, default_value_t = 1)]
    pub decimate: usize,
    #[command(flatten)]
    pub rectification: AlphaArgs,
}

impl PreprocessArgs {
    /// The rectification scaling.
    pub fn alpha(&self) -> f64 {
        self.rectification.alpha
    }
}
