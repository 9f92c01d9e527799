//! The warning of an implausibly sparse disparity map, in the command's own flag names
//! (the diagnosis is `parallax_stereo::diagnose`).

use parallax_image::Image;
use parallax_stereo::diagnose::{diagnose_sparse_map, SparseCause};
use parallax_stereo::{StereoEngine, StereoPair};

/// Prints a warning on stderr when `disparity` (of `pair`, made by `engine`) is implausibly
/// sparse, naming the likely cause. Returns the warning.
pub fn warn_if_sparse(
    engine: &mut StereoEngine,
    pair: &StereoPair,
    disparity: &Image<f32>,
) -> Option<String> {
    let sparse = diagnose_sparse_map(engine, pair, disparity)?;
    let range = "--num-disparities / --min-disparity may not cover the scene";
    let cause = match sparse.cause {
        SparseCause::Swapped { swapped_fraction } => format!(
            "left and right look swapped: with the images exchanged {:.0} % match (--left is the left camera's image)",
            100.0 * swapped_fraction
        ),
        SparseCause::Uncalibrated => format!(
            "the pair may not be rectified (give --calib), left and right may be swapped, or {range}"
        ),
        SparseCause::Calibrated => format!(
            "left and right may be swapped, the calibration may not belong to these images, or {range}"
        ),
    };
    let text = format!(
        "warning: only {:.1} % of the pixels have a disparity; likely cause: {cause}",
        100.0 * sparse.valid_fraction
    );
    eprintln!("{text}");
    Some(text)
}
