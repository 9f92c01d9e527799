//! The measured side of the study: the matcher run on a (decimated) pair with a search
//! range fitted to the ground truth, its disparity noise against that truth, and each
//! point's height noise from the stereo error model.

use parallax_geometry::GroundFromCamera;
use parallax_image::{decimate_gray, decimate_mean_f32, decimation_steps, GrayImage, Image};
use parallax_matcher::{DisparityMatcher, Matcher, MatcherParams};
use parallax_scene::{Scene, SceneCalib};
use parallax_terrain::{StereoErrorModel, StereoHeightNoise};

use super::disparity_noise;
use crate::LabError;

/// Disparity search ranges are rounded up to this multiple.
const DISPARITY_RANGE_MULTIPLE: usize = 16;
/// Extra disparities searched beyond the largest ground-truth disparity.
const DISPARITY_MARGIN_PX: usize = 4;

/// A matched pair: the disparity map, its robust noise σ (px) and density against the
/// ground truth (when there is one).
pub struct Matched {
    pub disparity: Image<f32>,
    pub noise_px: Option<f64>,
    pub density: Option<f64>,
}

/// Matches `left`/`right` with `matcher`, its range set to cover the largest GT
/// disparity (+4, rounded up to 16; at least `calib.ndisp` up to half the width).
pub fn match_pair(
    left: &GrayImage,
    right: &GrayImage,
    gt: Option<&Image<f32>>,
    calib: &SceneCalib,
    matcher: &MatcherParams,
) -> Result<Matched, LabError> {
    let max_gt = gt
        .map(|g| {
            g.data()
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f32, |a, &b| a.max(b))
        })
        .unwrap_or(0.0);
    // A corrupt GT (say 1e30 px) must not overflow the range: no disparity searched can
    // exceed the image width anyway.
    let max_gt_px = (max_gt.ceil() as usize).min(left.width());
    let wanted = (max_gt_px + DISPARITY_MARGIN_PX).max(calib.ndisp.min(left.width() / 2));
    let range = wanted.div_ceil(DISPARITY_RANGE_MULTIPLE) * DISPARITY_RANGE_MULTIPLE;
    let params = MatcherParams {
        disparity_range: range
            .min(
                left.width()
                    .saturating_sub(matcher.correlation_window_size + 1),
            )
            .max(1),
        ..matcher.clone()
    };
    let mut m = Matcher::new(params).map_err(|e| {
        LabError::context(
            "invalid scene parameter matcher (expected valid matcher parameters)",
            e,
        )
    })?;
    let disparity = m.compute(left, right)?;
    let (noise_px, density) = gt
        .map(|g| disparity_noise(&disparity, g))
        .unwrap_or((None, None));
    Ok(Matched {
        disparity,
        noise_px,
        density,
    })
}

/// The per-point height noise of `calib`'s rig at `pose` with disparity noise
/// `disparity_sigma_px` (`None` when σ_d is 0: the maps ignore uncertainty).
pub fn height_noise(
    calib: &SceneCalib,
    pose: &GroundFromCamera,
    disparity_sigma_px: f64,
) -> Result<Option<StereoHeightNoise>, LabError> {
    if disparity_sigma_px == 0.0 {
        return Ok(None);
    }
    let model = StereoErrorModel {
        focal_px: calib.focal_px,
        baseline_m: calib.baseline_m,
        disparity_sigma_px,
    };
    StereoHeightNoise::new(&model, pose)
        .map(Some)
        .map_err(|e| LabError::context("invalid stereo error model", e))
}

/// The scene's pair and GT disparity decimated by `factor` (box average, as the paper).
pub(crate) fn decimate_pair(
    scene: &Scene,
    factor: usize,
) -> Result<(GrayImage, GrayImage, Option<Image<f32>>), LabError> {
    let (mut l, mut r, mut d) = (
        scene.left.clone(),
        scene.right.clone(),
        scene.disparity_gt.clone(),
    );
    let steps = decimation_steps(factor).ok_or_else(|| LabError::Size {
        what: format!("decimation factor {factor} is not a power of two"),
    })?;
    for step in steps {
        l = decimate_gray(&l, step)?;
        r = decimate_gray(&r, step)?;
        d = d
            .map(|g| decimate_mean_f32(&g, step, 1.0 / step as f32))
            .transpose()?;
    }
    Ok((l, r, d))
}
