//! Likely mistakes that would otherwise pass silently: a disparity map that is almost
//! empty usually means the images are swapped, the pair is not rectified, or the search
//! range is wrong. When the map is that sparse, an uncalibrated pair is matched once more
//! with left and right exchanged (cheap next to a user's lost afternoon) to tell which.

use parallax_image::Image;

use crate::calib::StereoCalibration;
use crate::engine::StereoEngine;
use crate::source::StereoPair;

/// Below this fraction of valid pixels a map is implausible for a real scene.
pub const SPARSE_FRACTION: f64 = 0.05;
/// Below this fraction the pair is also matched swapped (semi-global matching stays near
/// 10 % on a swapped pair, where block matching drops to 2 %), and an uncalibrated pair
/// is reported as possibly unrectified.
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
        // an uncalibrated pair this sparse is most often unrectified (raw MYNT S images
        // keep 22 % with SGM): say so below CHECK_SWAP_FRACTION already
        _ if pair.calibration.is_none() => SparseCause::Uncalibrated,
        _ if fraction >= SPARSE_FRACTION => return None,
        _ => SparseCause::Calibrated,
    };
    Some(SparseMap {
        valid_fraction: fraction,
        cause,
    })
}

/// A principal point farther than this fraction of the image's width (or height) from the
/// image centre is implausible for these images: the calibration is likely another
/// camera's (e.g. a KITTI `P0..P3` file, which has no image size, on other images).
pub const PRINCIPAL_POINT_OFF_CENTRE: f64 = 0.25;

/// A calibration whose principal point does not fit the images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrincipalPointMisfit {
    pub cx_px: f64,
    pub cy_px: f64,
    pub width: usize,
    pub height: usize,
}

/// `Some` when the left camera's principal point of `calib` lies farther than
/// [`PRINCIPAL_POINT_OFF_CENTRE`] of the image size from the centre of `width x height`
/// images.
pub fn principal_point_misfit(
    calib: &StereoCalibration,
    width: usize,
    height: usize,
) -> Option<PrincipalPointMisfit> {
    let (cx, cy) = (calib.left.cx_px(), calib.left.cy_px());
    let off = |c: f64, side: usize| {
        (c - (side as f64 - 1.0) / 2.0).abs() > PRINCIPAL_POINT_OFF_CENTRE * side as f64
    };
    (off(cx, width) || off(cy, height)).then_some(PrincipalPointMisfit {
        cx_px: cx,
        cy_px: cy,
        width,
        height,
    })
}

/// A fitted ground plane tilted up by more than this (the camera would look up at the
/// ground it stands on) is implausible: usually swapped images (the cloud is mirrored
/// behind the camera) or a wall taken for the ground.
pub const MIN_PLAUSIBLE_FIT_TILT_DEG: f64 = -5.0;
/// A fitted camera height below this is implausible for a camera over its ground.
pub const MIN_PLAUSIBLE_FIT_HEIGHT_M: f64 = 0.1;

/// What is implausible about a fitted ground pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroundFitProblem {
    /// The camera would look up at the plane (tilt below [`MIN_PLAUSIBLE_FIT_TILT_DEG`]).
    LooksUp { tilt_deg: f64 },
    /// The camera sits less than [`MIN_PLAUSIBLE_FIT_HEIGHT_M`] above the plane.
    TooLow { camera_height_m: f64 },
}

/// `Some` when a fitted ground pose is implausible for a camera over its ground.
pub fn implausible_ground_fit(camera_height_m: f64, tilt_deg: f64) -> Option<GroundFitProblem> {
    if tilt_deg < MIN_PLAUSIBLE_FIT_TILT_DEG {
        Some(GroundFitProblem::LooksUp { tilt_deg })
    } else if camera_height_m < MIN_PLAUSIBLE_FIT_HEIGHT_M {
        Some(GroundFitProblem::TooLow { camera_height_m })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::RectifiedGeometry;

    #[test]
    fn an_off_centre_principal_point_is_a_misfit_and_a_centred_one_is_not() {
        let g = |cx: f64, cy: f64| RectifiedGeometry {
            width: 0,
            height: 0,
            f_px: 700.0,
            fy_px: 700.0,
            cx_px: cx,
            cy_px: cy,
            doffs_px: 0.0,
            baseline_m: 0.5,
        };
        // KITTI's P2 on 752x480 images
        let kitti = StereoCalibration::from_geometry(&g(609.6, 172.9), "kitti");
        assert!(principal_point_misfit(&kitti, 752, 480).is_some());
        assert!(principal_point_misfit(&kitti, 1241, 376).is_none());
        let centred = StereoCalibration::from_geometry(&g(380.0, 230.0), "mynt");
        assert!(principal_point_misfit(&centred, 752, 480).is_none());
    }

    #[test]
    fn a_fit_that_looks_up_or_sits_on_the_ground_is_implausible() {
        assert!(matches!(
            implausible_ground_fit(0.36, -18.2),
            Some(GroundFitProblem::LooksUp { .. })
        ));
        assert!(matches!(
            implausible_ground_fit(0.08, 10.0),
            Some(GroundFitProblem::TooLow { .. })
        ));
        assert_eq!(implausible_ground_fit(0.46, -0.8), None);
        assert_eq!(implausible_ground_fit(1.44, 25.0), None);
    }
}
