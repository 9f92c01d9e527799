//! Warnings for likely mistakes that would otherwise pass silently: a disparity map that
//! is almost empty usually means the images are swapped, the pair is not rectified, or the
//! search range is wrong. When the map is that sparse, the pair is matched once more with
//! left and right exchanged (cheap next to a user's lost afternoon) to tell which.

use parallax_image::Image;
use parallax_stereo::{StereoEngine, StereoPair};

/// Below this fraction of valid pixels a map is implausible for a real scene.
pub const SPARSE_FRACTION: f64 = 0.05;
/// Below this fraction the pair is also matched swapped (semi-global matching stays near
/// 10 % on a swapped pair, where block matching drops to 2 %).
pub const CHECK_SWAP_FRACTION: f64 = 0.25;

/// The fraction of finite values of `d`.
pub fn valid_fraction(d: &Image<f32>) -> f64 {
    d.data().iter().filter(|v| v.is_finite()).count() as f64 / d.len().max(1) as f64
}

/// Prints a warning on stderr when `disparity` (of `pair`, made by `engine`) is implausibly
/// sparse, naming the likely cause. Returns the warning (tests read it).
pub fn warn_if_sparse(
    engine: &mut StereoEngine,
    pair: &StereoPair,
    disparity: &Image<f32>,
) -> Option<String> {
    let fraction = valid_fraction(disparity);
    if fraction >= CHECK_SWAP_FRACTION {
        return None;
    }
    let swapped = StereoPair {
        left: pair.right.clone(),
        right: pair.left.clone(),
        calibration: None,
        name: pair.name.clone(),
        left_path: pair.right_path.clone(),
        right_path: pair.left_path.clone(),
    };
    let swapped_fraction = (pair.calibration.is_none())
        .then(|| {
            engine
                .rectify(&swapped)
                .and_then(|(r, _)| engine.disparity(&r))
                .ok()
        })
        .flatten()
        .map(|d| valid_fraction(&d));
    let cause = match swapped_fraction {
        Some(s) if s >= 2.0 * fraction.max(0.01) && s >= 0.4 => format!(
            "left and right look swapped: with the images exchanged {:.0} % match (--left is the left camera's image)",
            100.0 * s
        ),
        _ if fraction >= SPARSE_FRACTION => return None,
        _ if pair.calibration.is_none() => "the pair may not be rectified (give --calib), left and right may be swapped, \
             or --num-disparities / --min-disparity may not cover the scene"
            .to_string(),
        _ => "left and right may be swapped, the calibration may not belong to these images, \
             or --num-disparities / --min-disparity may not cover the scene"
            .to_string(),
    };
    let text = format!(
        "warning: only {:.1} % of the pixels have a disparity; likely cause: {cause}",
        100.0 * fraction
    );
    eprintln!("{text}");
    Some(text)
}
