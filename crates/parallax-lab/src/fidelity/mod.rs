//! The terrain-fidelity study (paper Section 7.2, answered with numbers): for every
//! scene × image size (by decimation, as the paper) × cell size, stereo → point cloud
//! → terrain map, scored against the truth (see [`score`] for the exact definitions),
//! beside eq. 12's predicted detection range and the fitted acuity model's.
//!
//! The scenes and their truth are `parallax-scene`, the stereo matcher
//! `parallax-matcher`, the reprojection `parallax-stereo`, the map `parallax-terrain`, the
//! equations `parallax-design`, the sizes and the statistics `parallax-bench`; this module
//! only wires them and keeps score.

pub mod figures;
pub mod fit;
pub mod matching;
pub mod points;
mod result;
pub mod score;
pub mod summary;

use std::path::PathBuf;

use parallax_bench::{ImageSize, SizeSpec};
use parallax_design::{acuity, equations};
use parallax_geometry::GroundFromCamera;
use parallax_matcher::MatcherParams;
use parallax_scene::{Rock, Scene, DISPARITY_FILE};
use parallax_terrain::{
    fit_ground_plane, GroundFitParams, Layer, TerrainMap, TerrainParams, DEFAULT_DISPARITY_SIGMA_PX,
};
use serde::{Deserialize, Serialize};

use crate::LabError;
use matching::decimate_pair;
pub use matching::{height_noise, match_pair, Matched};
pub use points::{
    camera_points, disparity_noise, fov_deg, ground_points, height_points, map_of, measured_map,
};
pub use result::FidelityResult;
pub use score::{known_range_m, score_map, MapScore, RangeBin, RockObservation, ScoreParams};
pub use summary::{summarize, SizeCellSummary};

/// The paper's sub-pixel resolution (SVS: 1/8 pixel).
pub const DISPARITY_STEP_PX: f64 = 0.125;
/// Smallest obstacle height h_obs (Hyperion: 0.2 m); eq. 12 resolves h_obs/2.
pub const OBSTACLE_HEIGHT_M: f64 = 0.2;
/// Default depth of the known-range bands and the known fraction.
pub const BAND_M: f64 = 0.5;
pub const KNOWN_FRACTION: f64 = 0.5;
/// The decimation factor that makes `spec` from a `width × height` scene (`native` is /1);
/// the message says why there is none.
pub fn decimation_factor(spec: &SizeSpec, width: usize, height: usize) -> Result<usize, String> {
    let scene = ImageSize::new(width, height);
    spec.decimation_factor_from(scene).ok_or_else(|| {
        format!(
            "{spec} is not a power-of-two decimation of the {scene} scene (use /1, /2, /4 or /8)"
        )
    })
}

/// Where the disparity of the measured map comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DisparitySource {
    /// Parallax's matcher (`matcher.algorithm`: block or semi-global) on the (decimated) pair.
    Matcher,
    /// The scene's ground-truth disparity, decimated (a self-check of the scorer).
    GroundTruth,
}

/// Options of the study.
#[derive(Clone, Debug)]
pub struct FidelityConfig {
    /// Sizes to study: `COLUMNSxROWS` (a power-of-two decimation of each scene), `/FACTOR`
    /// or `native`.
    pub sizes: Vec<SizeSpec>,
    pub cells_m: Vec<f64>,
    pub matcher: MatcherParams,
    /// Map options (the cell is replaced per run; the extent is kept).
    pub terrain: TerrainParams,
    pub score: ScoreParams,
    pub source: DisparitySource,
    /// σ_d of the stereo error model behind each measured point's height variance, px
    /// (0: the measured maps ignore uncertainty).
    pub disparity_sigma_px: f64,
}

impl FidelityConfig {
    /// What makes the measured maps, for figures ("Parallax SGM disparity").
    pub fn source_label(&self) -> String {
        match self.source {
            DisparitySource::Matcher => {
                format!(
                    "Parallax {} disparity",
                    self.matcher.algorithm.display_name()
                )
            }
            DisparitySource::GroundTruth => {
                "the scene's ground-truth disparity (scorer self-check)".to_string()
            }
        }
    }
}

impl Default for FidelityConfig {
    fn default() -> Self {
        Self {
            sizes: vec![
                SizeSpec::Fixed(ImageSize::new(320, 240)),
                SizeSpec::Fixed(ImageSize::new(160, 120)),
                SizeSpec::Fixed(ImageSize::new(80, 60)),
            ],
            cells_m: vec![0.125, 0.25],
            matcher: MatcherParams::default(),
            terrain: TerrainParams::default(),
            score: ScoreParams {
                band_m: BAND_M,
                known_fraction: KNOWN_FRACTION,
                obstacle_height_m: OBSTACLE_HEIGHT_M,
            },
            source: DisparitySource::Matcher,
            disparity_sigma_px: DEFAULT_DISPARITY_SIGMA_PX,
        }
    }
}

/// The maps of one scene, for the figures: truth per cell, measured per (size, cell).
pub struct SceneMaps {
    pub scene: String,
    /// What made the measured maps (e.g. "Parallax SGM disparity"), for the figure.
    pub source: String,
    /// What the truth maps are made of ("heightGT" or "gt-disparity"), for the figure.
    pub reference: String,
    pub truth: Vec<(f64, TerrainMap)>,
    pub measured: Vec<(String, f64, TerrainMap)>,
    pub rocks: Option<Vec<Rock>>,
}

/// The study of one scene.
pub struct SceneStudy {
    pub results: Vec<FidelityResult>,
    pub maps: SceneMaps,
}

/// The scene's directory (or its name, for a scene built in memory).
fn scene_path(scene: &Scene) -> PathBuf {
    scene
        .dir
        .clone()
        .unwrap_or_else(|| scene.name.clone().into())
}

fn study_err(scene: &Scene, message: String) -> LabError {
    LabError::Missing {
        path: scene_path(scene),
        what: message,
    }
}

/// The scene lacks `what`, as `source` (another crate's error) says.
fn study_cause(scene: &Scene, what: &str, source: impl Into<LabError>) -> LabError {
    LabError::context(
        format!("{}: missing {what}", scene_path(scene).display()),
        source,
    )
}

/// The ground pose: from `camera_height_m`/`tilt_deg` when the calibration has them,
/// else fitted to the ground-truth cloud (RANSAC plane, `parallax-terrain`).
pub fn ground_pose(scene: &Scene) -> Result<GroundFromCamera, LabError> {
    let c = &scene.calib;
    if let (Some(h), Some(t)) = (c.camera_height_m, c.tilt_deg) {
        // Through f32, as the map's pose has always been built.
        return GroundFromCamera::from_height_tilt(f64::from(h as f32), f64::from(t as f32))
            .map_err(|e| study_cause(scene, "a usable camera pose", e));
    }
    let gt = scene.disparity_gt.as_ref().ok_or_else(|| {
        study_err(
            scene,
            "disp0GT (needed to find the ground without camera_height_m/tilt_deg)".into(),
        )
    })?;
    let pts = camera_points(gt, c)?;
    fit_ground_plane(&pts, &GroundFitParams::default())
        .map_err(|e| study_cause(scene, "a ground plane in the GT cloud", e))
}

/// Runs the study on one scene.
pub fn study_scene(scene: &Scene, cfg: &FidelityConfig) -> Result<SceneStudy, LabError> {
    let gt = scene.disparity_gt.as_ref().ok_or_else(|| {
        study_err(
            scene,
            format!(
                "{} (the fidelity study needs the ground-truth disparity)",
                DISPARITY_FILE
            ),
        )
    })?;
    let pose = ground_pose(scene)?;
    let camera_height_m = pose.camera_height_m();
    let gt_ground = ground_points(&camera_points(gt, &scene.calib)?, &pose);
    let truth_points = scene.height_gt.as_ref().map(height_points);
    let reference = if truth_points.is_some() {
        "heightGT"
    } else {
        "gt-disparity"
    };
    let mut truth_maps = Vec::new();
    let mut visible_sets = Vec::new();
    for &cell in &cfg.cells_m {
        let truth = match &truth_points {
            Some(p) => map_of(&cfg.terrain, cell, p, None)?,
            None => map_of(&cfg.terrain, cell, &gt_ground, None)?,
        };
        let seen = map_of(&cfg.terrain, cell, &gt_ground, Some(1))?;
        let visible: Vec<bool> = seen.layer(Layer::Count).iter().map(|&n| n >= 1.0).collect();
        truth_maps.push((cell, truth));
        visible_sets.push(visible);
    }
    let mut results = Vec::new();
    let mut measured_maps = Vec::new();
    for spec in &cfg.sizes {
        let factor = decimation_factor(spec, scene.left.width(), scene.left.height()).map_err(
            |message| LabError::Size {
                what: format!("{}: {message}", scene_path(scene).display()),
            },
        )?;
        let (left, right, gt_k) = decimate_pair(scene, factor)?;
        let mut calib = scene.calib.decimated(factor);
        calib.width = left.width();
        calib.height = left.height();
        let size = format!("{}x{}", left.width(), left.height());
        let (disparity, noise, density) = match cfg.source {
            DisparitySource::GroundTruth => {
                let d = gt_k
                    .clone()
                    .ok_or_else(|| study_err(scene, "disp0GT".into()))?;
                (d, Some(0.0), Some(1.0))
            }
            DisparitySource::Matcher => {
                let m = match_pair(&left, &right, gt_k.as_ref(), &calib, &cfg.matcher)
                    .map_err(|e| study_cause(scene, &format!("a matchable pair at {size}"), e))?;
                (m.disparity, m.noise_px, m.density)
            }
        };
        let points = ground_points(&camera_points(&disparity, &calib)?, &pose);
        // The GT disparity (the scorer's self-check) has no matcher noise.
        let height_sigma = match cfg.source {
            DisparitySource::GroundTruth => None,
            DisparitySource::Matcher => height_noise(&calib, &pose, cfg.disparity_sigma_px)?,
        };
        let fov = fov_deg(&calib);
        let columns = left.width() as u32;
        let half_h = cfg.score.obstacle_height_m * equations::NYQUIST_RESOLVE_FRACTION;
        let d12 =
            equations::detection_range_m(half_h, calib.baseline_m, columns, fov, DISPARITY_STEP_PX);
        let predicted = equations::ground_range_m(d12, camera_height_m);
        for (k, &cell) in cfg.cells_m.iter().enumerate() {
            let map = measured_map(&cfg.terrain, cell, &points, height_sigma.as_ref())?;
            let (_, truth) = &truth_maps[k];
            let s = score_map(
                &map,
                truth,
                &visible_sets[k],
                scene.rocks.as_deref(),
                &cfg.score,
            );
            let acuity_known = acuity::known_range_m(
                columns,
                fov,
                cell,
                camera_height_m,
                f64::from(cfg.terrain.min_points),
            );
            let acuity_detect = acuity::acuity_detection_range_m(
                half_h,
                calib.baseline_m,
                columns,
                fov,
                DISPARITY_STEP_PX,
                acuity::FITTED_DISPARITY_NOISE_PX,
                cell,
                camera_height_m,
                f64::from(cfg.terrain.min_points),
            );
            results.push(FidelityResult {
                scene: scene.name.clone(),
                size: size.clone(),
                width: left.width(),
                height: left.height(),
                cell_m: cell,
                reference: reference.to_string(),
                score: s,
                predicted_detection_range_m: predicted,
                acuity_known_range_m: acuity_known,
                acuity_detection_range_m: acuity_detect,
                disparity_noise_px: noise,
                density,
                focal_px: calib.focal_px,
                fov_deg: fov,
                camera_height_m,
                baseline_m: calib.baseline_m,
            });
            measured_maps.push((size.clone(), cell, map));
        }
    }
    Ok(SceneStudy {
        results,
        maps: SceneMaps {
            scene: scene.name.clone(),
            source: cfg.source_label(),
            reference: reference.to_string(),
            truth: truth_maps,
            measured: measured_maps,
            rocks: scene.rocks.clone(),
        },
    })
}
