//! Likely mistakes that would otherwise pass silently: a disparity map that is almost
//! empty usually means the images are swapped, the pair is not rectified, or the search
//! range is wrong. When the map is that sparse, an uncalibrated pair is matched once more
//! with left and right exchanged (cheap next to a user's lost afternoon) to tell which.

use parallax_image::Image;

use crate::engine::StereoEngine;
use crate::source::StereoPair;

/// Below this fraction of valid pixels a map is implausible for a real scene.
pub const SPARSE_FRACTION: f64 = 0.05;
/// Below this fraction the pair is also matched swapped (semi-global matching stays near
/// 10 % on a swapped pair, where block matching drops to 2 %).
pub const CHECK_SWAP_FRACTION: f64 = 0.25;

/// The fraction of finite values of `d`.
pub fn valid_fraction(d: &Image<f32>) -> f64 {
    d.data().iter().filter(|v| v.is_finite()).count() as f64 / d.len().max(1) as f64
}

/// Why a map is implausibly sparse, as far as can be told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SparseCause {
    /// With left and right exchanged this fraction of pixels matches.
    Swapped { swapped_fraction: f64 },
    /// An uncalibrated pair: not rectified, swapped, or a range that misses the scene.
    Uncalibrated,
    /// A calibrated pair: swapped, a calibration of other images, or the range.
    Calibrated,
}

/// An implausibly sparse map and its likely cause.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SparseMap {
    pub valid_fraction: f64,
    pub cause: SparseCause,
}

/// `Some` when `disparity` (of `pair`, made by `engine`) is implausibly sparse.
pub fn diagnose_sparse_map(
    engine: &mut StereoEngine,
    pair: &StereoPair,
    disparity: &Image<f32>,
) -> Option<SparseMap> {
    let fraction = valid_fraction(disparity);
    if fraction >= CHECK_SWAP_FRACTION {
        return None;
    }
    // a calibration belongs to its sides: only an uncalibrated pair can be swapped back
    let swapped_fraction = pair.calibration.is_none().then(|| {
        let swapped = StereoPair {
            left: pair.right.clone(),
            right: pair.left.clone(),
            calibration: None,
            name: pair.name.clone(),
            left_path: pair.right_path.clone(),
            right_path: pair.left_path.clone(),
        };
        engine
            .rectify(&swapped)
            .and_then(|(r, _)| engine.disparity(&r))
            .map(|d| valid_fraction(&d))
            .ok()
    });
    let cause = match swapped_fraction.flatten() {
        Some(s) if s >= 2.0 * fraction.max(0.01) && s >= 0.4 => SparseCause::Swapped {
            swapped_fraction: s,
        },
        _ if fraction >= SPARSE_FRACTION => return None,
        _ if pair.calibration.is_none() => SparseCause::Uncalibrated,
        _ => SparseCause::Calibrated,
    };
    Some(SparseMap {
        valid_fraction: fraction,
        cause,
    })
}
