//! The warning of an implausibly sparse disparity map, in the command's own flag names
//! (the diagnosis is `parallax_stereo::diagnose`).

use parallax_image::Image;
use parallax_stereo::diagnose::{
    diagnose_sparse_map, implausible_ground_fit, principal_point_misfit, GroundFitProblem,
    SparseCause,
};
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

/// Warns when the pair's calibration does not fit its images (principal point far off
/// the image centre: likely another camera's calibration). Returns the warning.
pub fn warn_if_calibration_misfits(pair: &StereoPair) -> Option<String> {
    let calib = pair.calibration.as_ref()?;
    let m = principal_point_misfit(calib, pair.left.width(), pair.left.height())?;
    let text = format!(
        "warning: the calibration's principal point ({:.1}, {:.1}) px is far from the centre of these {}x{} images: it is likely another camera's calibration (a KITTI P-file has no image size; --cameras picks its camera){}",
        m.cx_px,
        m.cy_px,
        m.width,
        m.height,
        match calib.image_size {
            Some(s) if s.width != m.width || s.height != m.height => format!("; it was made for {}x{}", s.width, s.height),
            _ => String::new(),
        }
    );
    eprintln!("{text}");
    Some(text)
}

/// Warns when a fitted ground pose is implausible, with its likely cause.
pub fn warn_if_ground_fit_implausible(camera_height_m: f64, tilt_deg: f64) -> Option<String> {
    let text = match implausible_ground_fit(camera_height_m, tilt_deg)? {
        GroundFitProblem::LooksUp { tilt_deg } => format!(
            "warning: the fitted ground is tilted {tilt_deg:.1} deg (the camera would look up at its own ground); likely cause: left and right swapped (--left is the left camera's image), or a wall taken for the ground: give --camera-height-m and --tilt-deg"
        ),
        GroundFitProblem::TooLow { camera_height_m } => format!(
            "warning: the fitted ground is only {camera_height_m:.3} m below the camera; likely cause: left and right swapped, or a near surface taken for the ground: give --camera-height-m and --tilt-deg"
        ),
    };
    eprintln!("{text}");
    Some(text)
}

/// Warns when a sparse pair matches much more with its images exchanged.
pub fn warn_if_swapped(check: &parallax_lab::terrain_input::SwapCheck) -> Option<String> {
    if !check.looks_swapped() {
        return None;
    }
    let text = format!(
        "warning: only {} points matched, and {} with --left and --right exchanged; likely cause: left and right swapped (--left is the left camera's image)",
        check.points_as_given, check.points_swapped
    );
    eprintln!("{text}");
    Some(text)
}
