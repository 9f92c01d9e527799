//! The instrumented stereo engine (the paper's `StereoEngine`): three stages,
//! [`StereoEngine::rectify`] (`preProcessImages`), [`StereoEngine::disparity`]
//! (`generateDisparity`, by `parallax_matcher::Matcher`: block or semi-global matching) and
//! [`StereoEngine::point_cloud`] (`generatePtCloud`); [`StereoEngine::process`] runs all
//! three on a pair and returns a [`Frame`] with each stage's timing.

use parallax_image::{Image, INVALID_DISPARITY};
use parallax_matcher::{DisparityMatcher, Matcher, MatcherParams};

use crate::calib::{RectifiedGeometry, StereoCalibration};
use parallax_geometry::{GroundFromCamera, GroundPose};

use crate::cloud::{disparity_to_points, disparity_to_points_into, CloudFrame, PointCloud};
use crate::error::StereoError;
use crate::instrument::{
    Instrument, StageTiming, STAGE_DISPARITY, STAGE_POINT_CLOUD, STAGE_RECTIFY,
};
use crate::rectify::{
    copy_into, validate_alpha, RectifiedPair, Rectifier, ALPHA_DEFAULT, MASK_VALID,
};
use crate::source::StereoPair;

/// Engine settings.
#[derive(Clone, Debug)]
pub struct EngineConfig {
    pub matcher: MatcherParams,
    /// Rectification scaling (-1 OpenCV default, 0 valid pixels only, 1 all pixels).
    pub alpha: f64,
    /// Compute the point cloud (needs a calibration).
    pub cloud: bool,
    /// Express the cloud in the ground frame instead of the camera frame.
    pub ground: Option<GroundPose>,
    /// Attach the rectified left grey level to each point.
    pub cloud_intensity: bool,
    /// Points farther than this (depth, metres) are left out of the cloud; `None` = the
    /// depth of [`CLOUD_MIN_DISPARITY_PX`] of disparity, `Some(inf)` = every point.
    pub max_range_m: Option<f64>,
}

/// The smallest disparity the cloud keeps by default, px: below 2 px the matcher's
/// sub-pixel noise (0.2 px measured, more under sensor noise) is over 10 % of the depth.
pub const CLOUD_MIN_DISPARITY_PX: f64 = 2.0;

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            matcher: MatcherParams::default(),
            alpha: ALPHA_DEFAULT,
            cloud: true,
            ground: None,
            cloud_intensity: true,
            max_range_m: None,
        }
    }
}

/// Everything one frame produced.
#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    pub rectified: RectifiedPair,
    /// Disparity of the rectified left image, pixels; invalid = +inf.
    pub disparity: Image<f32>,
    /// Geometry of the rectified pair (`None` without calibration).
    pub geometry: Option<RectifiedGeometry>,
    pub cloud: Option<PointCloud>,
    /// Stage timings in execution order (`rectify`, `disparity`, `point_cloud`).
    pub timings: Vec<StageTiming>,
}

/// A frame's outputs kept from frame to frame: [`StereoEngine::process_into`] fills them
/// in place, so a loop that hands the same buffers back allocates nothing per frame once
/// they have the pair's size (the [`Frame`] of [`StereoEngine::process`] is new each time).
#[derive(Debug)]
pub struct FrameBuffers {
    pub rectified: RectifiedPair,
    /// Disparity of the rectified left image, pixels; invalid = +inf.
    pub disparity: Image<f32>,
    /// Geometry of the rectified pair (`None` without calibration).
    pub geometry: Option<RectifiedGeometry>,
    /// The cloud, when the config makes one and the pair is calibrated (else its
    /// `points` are empty).
    pub cloud: PointCloud,
    /// Whether `cloud` is this frame's.
    pub has_cloud: bool,
    ray_x: Vec<f32>,
}

impl Default for FrameBuffers {
    fn default() -> Self {
        Self {
            rectified: RectifiedPair::default(),
            disparity: Image::new(0, 0, INVALID_DISPARITY),
            geometry: None,
            cloud: PointCloud::default(),
            has_cloud: false,
            ray_x: Vec::new(),
        }
    }
}

impl Default for PointCloud {
    /// An empty camera-frame cloud.
    fn default() -> Self {
        Self {
            width: 0,
            height: 0,
            points: Vec::new(),
            intensity: None,
            frame: CloudFrame::CameraOptical,
        }
    }
}

/// The stereo engine: keeps the matcher and the rectifier (maps) between frames.
pub struct StereoEngine {
    config: EngineConfig,
    matcher: Matcher,
    rectifier: Option<Rectifier>,
    /// The config's pose as a transform, validated once.
    ground_from_camera: Option<GroundFromCamera>,
}

impl StereoEngine {
    /// Validates the whole configuration (matcher, `alpha`, ground pose) up front, so that a
    /// bad option fails before any work, whether or not the pair needs rectifying.
    pub fn new(config: EngineConfig) -> Result<Self, StereoError> {
        validate_alpha(config.alpha)?;
        let ground_from_camera = config
            .ground
            .as_ref()
            .map(GroundFromCamera::from_pose)
            .transpose()?;
        let matcher = Matcher::new(config.matcher.clone())?;
        Ok(Self {
            config,
            matcher,
            rectifier: None,
            ground_from_camera,
        })
    }

    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// The rectifier of `calib`, built once and reused while the calibration is the same.
    pub fn rectifier_for(&mut self, calib: &StereoCalibration) -> Result<&Rectifier, StereoError> {
        let reuse = self
            .rectifier
            .as_ref()
            .is_some_and(|r| r.calibration() == calib);
        if !reuse {
            let mut rectifier = Rectifier::new(calib, self.config.alpha)?;
            // one thread stays one thread; otherwise both images at once
            rectifier.set_parallel(self.config.matcher.threads != 1);
            self.rectifier = Some(rectifier);
        }
        self.rectifier
            .as_ref()
            .ok_or_else(|| StereoError::Rectify("rectifier was not built".into()))
    }

    /// Stage 1 (`preProcessImages`): rectifies the pair when it has a calibration
    /// (already rectified pairs pass through); returns the pair and its geometry.
    pub fn rectify(
        &mut self,
        pair: &StereoPair,
    ) -> Result<(RectifiedPair, Option<RectifiedGeometry>), StereoError> {
        if !pair.left.same_size(&pair.right) {
            return Err(StereoError::PairSize {
                left: pair.name.clone() + " (left)",
                right: pair.name.clone() + " (right)",
                lw: pair.left.width(),
                lh: pair.left.height(),
                rw: pair.right.width(),
                rh: pair.right.height(),
            });
        }
        match &pair.calibration {
            None => Ok((
                RectifiedPair {
                    left: pair.left.clone(),
                    right: pair.right.clone(),
                    left_valid: None,
                    right_valid: None,
                },
                None,
            )),
            Some(calib) => {
                let rectifier = self.rectifier_for(calib)?;
                let out = rectifier.rectify(&pair.left, &pair.right)?;
                Ok((out, Some(rectifier.geometry())))
            }
        }
    }

    /// Errors when the disparity search range cannot fit an image `width` pixels wide.
    pub fn check_disparity_range(&self, width: usize) -> Result<(), StereoError> {
        let min = i64::from(self.config.matcher.min_disparity);
        let max = min + self.config.matcher.disparity_range as i64;
        if max > width as i64 || min <= -(width as i64) || self.config.matcher.disparity_range == 0
        {
            return Err(StereoError::DisparityRange { min, max, width });
        }
        Ok(())
    }

    /// Stage 2 (`generateDisparity`): block matching of the rectified pair, then every
    /// disparity whose left pixel or matched right pixel is outside the valid area is
    /// made invalid.
    pub fn disparity(&mut self, rectified: &RectifiedPair) -> Result<Image<f32>, StereoError> {
        self.check_disparity_range(rectified.left.width())?;
        let mut d = self.matcher.compute(&rectified.left, &rectified.right)?;
        mask_invalid(&mut d, rectified);
        Ok(d)
    }

    /// Stage 3 (`generatePtCloud`): reprojects the disparity (camera frame, or ground
    /// frame when the config has a pose).
    pub fn point_cloud(
        &self,
        disparity: &Image<f32>,
        rectified: &RectifiedPair,
        geometry: &RectifiedGeometry,
    ) -> Result<PointCloud, StereoError> {
        let intensity = self.config.cloud_intensity.then_some(&rectified.left);
        let max_range_m = self.config.max_range_m.unwrap_or_else(|| {
            geometry.f_px * geometry.baseline_m
                / (CLOUD_MIN_DISPARITY_PX + geometry.doffs_px).max(1e-9)
        });
        disparity_to_points(
            disparity,
            geometry,
            intensity,
            self.ground_from_camera.as_ref(),
            max_range_m,
        )
    }

    /// Runs the three stages on one pair, timing each.
    pub fn process(&mut self, pair: &StereoPair) -> Result<Frame, StereoError> {
        let mut inst = Instrument::new();
        let (rectified, geometry) = inst.time(STAGE_RECTIFY, || self.rectify(pair))?;
        let disparity = inst.time(STAGE_DISPARITY, || self.disparity(&rectified))?;
        let cloud = match (&geometry, self.config.cloud) {
            (Some(g), true) => Some(inst.time(STAGE_POINT_CLOUD, || {
                self.point_cloud(&disparity, &rectified, g)
            })?),
            _ => None,
        };
        Ok(Frame {
            name: pair.name.clone(),
            rectified,
            disparity,
            geometry,
            cloud,
            timings: inst.into_timings(),
        })
    }
}

impl StereoEngine {
    /// [`StereoEngine::process`] into `out`'s buffers (the same rectified pair, disparity
    /// and cloud, without the stage timings: the caller times the call).
    pub fn process_into(
        &mut self,
        pair: &StereoPair,
        out: &mut FrameBuffers,
    ) -> Result<(), StereoError> {
        if !pair.left.same_size(&pair.right) {
            // the same error as `rectify`'s
            return self.rectify(pair).map(|_| ());
        }
        out.geometry = match &pair.calibration {
            None => {
                copy_into(&pair.left, &mut out.rectified.left);
                copy_into(&pair.right, &mut out.rectified.right);
                out.rectified.left_valid = None;
                out.rectified.right_valid = None;
                None
            }
            Some(calib) => {
                let rectifier = self.rectifier_for(calib)?;
                rectifier.rectify_into(&pair.left, &pair.right, &mut out.rectified)?;
                Some(rectifier.geometry())
            }
        };
        self.check_disparity_range(out.rectified.left.width())?;
        self.matcher.compute_into(
            &out.rectified.left,
            &out.rectified.right,
            &mut out.disparity,
        )?;
        mask_invalid(&mut out.disparity, &out.rectified);
        out.has_cloud = false;
        if let (Some(g), true) = (&out.geometry, self.config.cloud) {
            let intensity = self.config.cloud_intensity.then_some(&out.rectified.left);
            let max_range_m = self.config.max_range_m.unwrap_or_else(|| {
                g.f_px * g.baseline_m / (CLOUD_MIN_DISPARITY_PX + g.doffs_px).max(1e-9)
            });
            disparity_to_points_into(
                &out.disparity,
                g,
                intensity,
                self.ground_from_camera.as_ref(),
                max_range_m,
                &mut out.cloud,
                &mut out.ray_x,
            )?;
            out.has_cloud = true;
        } else {
            out.cloud.points.clear();
        }
        Ok(())
    }
}

/// Invalidates disparities that use pixels outside the rectified images' valid areas.
pub fn mask_invalid(disparity: &mut Image<f32>, rectified: &RectifiedPair) {
    let w = disparity.width();
    for y in 0..disparity.height() {
        for x in 0..w {
            let d = disparity.get(x, y);
            if !d.is_finite() {
                continue;
            }
            let left_ok = rectified
                .left_valid
                .as_ref()
                .is_none_or(|m| m.get(x, y) == MASK_VALID);
            let xr = (x as f32 - d).round();
            let right_ok = xr >= 0.0
                && (xr as usize) < w
                && rectified
                    .right_valid
                    .as_ref()
                    .is_none_or(|m| m.get(xr as usize, y) == MASK_VALID);
            if !(left_ok && right_ok) {
                disparity.set(x, y, INVALID_DISPARITY);
            }
        }
    }
}
