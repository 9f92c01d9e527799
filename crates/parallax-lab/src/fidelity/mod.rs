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
mod result;
pub mod score;
pub mod summary;

use std::path::PathBuf;

use parallax_bench::stats::upper_median;
use parallax_bench::{ImageSize, SizeSpec};
use parallax_design::{acuity, equations};
use parallax_geometry::GroundFromCamera;
use parallax_image::{decimate_gray, decimate_mean_f32, decimation_steps, GrayImage, Image};
use parallax_matcher::{Matcher, MatcherParams};
use parallax_scene::{HeightGrid, Rock, Scene, SceneCalib, DISPARITY_FILE};
use parallax_stereo::disparity_to_points_camera;
use parallax_terrain::{
    fit_ground_plane, GroundFitParams, Layer, TerrainMap, TerrainMapper, TerrainParams,
};
use serde::{Deserialize, Serialize};

use crate::LabError;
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
/// Disparity search ranges are rounded up to this multiple.
const DISPARITY_RANGE_MULTIPLE: usize = 16;
/// Extra disparities searched beyond the largest ground-truth disparity.
const DISPARITY_MARGIN_PX: usize = 4;
/// Robust σ from the median absolute deviation of a normal distribution.
const MAD_TO_SIGMA: f64 = 1.4826;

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
    /// Parallax's block matcher on the (decimated) pair.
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
        }
    }
}

/// The maps of one scene, for the figures: truth per cell, measured per (size, cell).
pub struct SceneMaps {
    pub scene: String,
    pub truth: Vec<(f64, TerrainMap)>,
    pub measured: Vec<(String, f64, TerrainMap)>,
    pub rocks: Option<Vec<Rock>>,
}

/// The study of one scene.
pub struct SceneStudy {
    pub results: Vec<FidelityResult>,
    pub maps: SceneMaps,
}

fn decimate_pair(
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

/// Camera-frame points of a disparity map (NaN = none).
fn camera_points(d: &Image<f32>, calib: &SceneCalib) -> Result<Vec<[f32; 3]>, LabError> {
    let cloud =
        disparity_to_points_camera(d, &calib.rectified_geometry(), None).map_err(|source| {
            LabError::StereoAt {
                what: "disparity: missing a valid point cloud".into(),
                source,
            }
        })?;
    Ok(cloud.points)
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

fn ground_points(camera: &[[f32; 3]], pose: &GroundFromCamera) -> Vec<[f32; 3]> {
    camera
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .map(|&p| pose.apply_f32(p))
        .collect()
}

fn height_points(h: &HeightGrid) -> Vec<[f32; 3]> {
    let g = &h.geometry;
    let mut pts = Vec::with_capacity(g.columns * g.rows);
    for j in 0..g.rows {
        let y = (g.y_max_m - j as f64 * g.cell_m) as f32;
        for i in 0..g.columns {
            let x = (g.x_min_m + i as f64 * g.cell_m) as f32;
            pts.push([x, y, h.heights_m[j * g.columns + i]]);
        }
    }
    pts
}

fn map_of(
    params: &TerrainParams,
    cell_m: f64,
    points: &[[f32; 3]],
    min_points: Option<u32>,
) -> Result<TerrainMap, LabError> {
    let p = TerrainParams {
        cell_m: cell_m as f32,
        min_points: min_points.unwrap_or(params.min_points),
        ..params.clone()
    };
    let mut mapper = TerrainMapper::new(p).map_err(|e| {
        LabError::context(
            "invalid scene parameter terrain (expected valid terrain-map options)",
            e,
        )
    })?;
    Ok(mapper.map(points).clone())
}

/// Robust σ (1.4826 × the upper-median absolute deviation from the upper median) and
/// density of `d` against `gt` (pixels valid in `gt`).
pub fn disparity_noise(d: &Image<f32>, gt: &Image<f32>) -> (Option<f64>, Option<f64>) {
    let e = crate::disparity_score::errors_against_truth(d, gt);
    if e.errors_px.is_empty() {
        return (None, (e.truth_pixels > 0).then_some(0.0));
    }
    let m = upper_median(&e.errors_px);
    let dev: Vec<f64> = e.errors_px.iter().map(|x| (x - m).abs()).collect();
    let mad = upper_median(&dev);
    (Some(MAD_TO_SIGMA * mad), e.density())
}

/// Horizontal field of view of a calibration, degrees: Γ = 2 atan(W / 2f), the inverse of
/// `parallax_design::equations::focal_length_px`.
pub fn fov_deg(c: &SceneCalib) -> f64 {
    2.0 * (c.width as f64 / (2.0 * c.focal_px)).atan().to_degrees()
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
                let max_gt = gt_k
                    .as_ref()
                    .map(|g| {
                        g.data()
                            .iter()
                            .filter(|v| v.is_finite())
                            .fold(0.0f32, |a, &b| a.max(b))
                    })
                    .unwrap_or(0.0);
                // A corrupt GT (say 1e30 px) must not overflow the range: no disparity
                // searched can exceed the image width anyway.
                let max_gt_px = (max_gt.ceil() as usize).min(left.width());
                let wanted =
                    (max_gt_px + DISPARITY_MARGIN_PX).max(calib.ndisp.min(left.width() / 2));
                let range = wanted.div_ceil(DISPARITY_RANGE_MULTIPLE) * DISPARITY_RANGE_MULTIPLE;
                let params = MatcherParams {
                    disparity_range: range
                        .min(
                            left.width()
                                .saturating_sub(cfg.matcher.correlation_window_size + 1),
                        )
                        .max(1),
                    ..cfg.matcher.clone()
                };
                let mut m = Matcher::new(params).map_err(|e| {
                    LabError::context(
                        "invalid scene parameter matcher (expected valid matcher parameters)",
                        e,
                    )
                })?;
                let d = m
                    .compute(&left, &right)
                    .map_err(|e| study_cause(scene, &format!("a matchable pair at {size}"), e))?;
                let (n, dens) = gt_k
                    .as_ref()
                    .map(|g| disparity_noise(&d, g))
                    .unwrap_or((None, None));
                (d, n, dens)
            }
        };
        let points = ground_points(&camera_points(&disparity, &calib)?, &pose);
        let fov = fov_deg(&calib);
        let columns = left.width() as u32;
        let half_h = cfg.score.obstacle_height_m * equations::NYQUIST_RESOLVE_FRACTION;
        let d12 =
            equations::detection_range_m(half_h, calib.baseline_m, columns, fov, DISPARITY_STEP_PX);
        let predicted = equations::ground_range_m(d12, camera_height_m);
        for (k, &cell) in cfg.cells_m.iter().enumerate() {
            let map = map_of(&cfg.terrain, cell, &points, None)?;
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
            truth: truth_maps,
            measured: measured_maps,
            rocks: scene.rocks.clone(),
        },
    })
}
