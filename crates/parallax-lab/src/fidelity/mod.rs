//! The terrain-fidelity study (paper Section 7.2, answered with numbers): for every
//! scene × image size (by decimation, as the paper) × cell size, stereo → point cloud
//! → terrain map, scored against the truth (see [`score`] for the exact definitions),
//! beside eq. 12's predicted detection range and the fitted acuity model's.
//!
//! The scenes and their truth are `parallax-scene`, the stereo matcher
//! `parallax-matcher`, the reprojection `parallax-stereo`, the map `parallax-terrain`, the
//! equations `parallax-design`, the sizes and the statistics `parallax-bench`; this module
//! only wires them and keeps score.

mod error;
pub mod figures;
pub mod fit;
pub mod score;
pub mod summary;

use std::path::PathBuf;

use parallax_bench::stats::upper_median;
use parallax_bench::{ImageSize, SizeSpec};
use parallax_design::{acuity, equations};
use parallax_image::{decimate_gray, decimate_mean_f32, GrayImage, Image};
use parallax_matcher::{BlockMatcher, MatcherParams};
use parallax_scene::{HeightGrid, Rock, Scene, SceneCalib, DISPARITY_FILE};
use parallax_stereo::disparity_to_points_camera;
use parallax_terrain::{
    fit_ground_plane, GroundFitParams, GroundFromCamera, Layer, TerrainMap, TerrainMapper,
    TerrainParams,
};
use serde::{Deserialize, Serialize};

pub use error::FidelityError;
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

/// One scene × size × cell result (the JSON `results` entries).
///
/// The map's scores are [`MapScore`], flattened: the JSON object has its keys beside the
/// others. (`serde_json` writes the keys of the `parallax fidelity` document sorted, so the
/// position of `score` among the fields does not change the file.)
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FidelityResult {
    pub scene: String,
    pub size: String,
    pub width: usize,
    pub height: usize,
    pub cell_m: f64,
    /// "heightGT" (true height field) or "gt-disparity" (map from the GT disparity).
    pub reference: String,
    /// Known range, recall, false alarms, detection range, per-range bins and rocks seen.
    #[serde(flatten)]
    pub score: MapScore,
    /// Eq. 12 on the ground: sqrt(d_max² − H²) with h = h_obs/2, Δdisp = 1/8.
    pub predicted_detection_range_m: f64,
    /// The fitted acuity model's known range and detection range (ground y).
    pub acuity_known_range_m: f64,
    pub acuity_detection_range_m: f64,
    /// Matcher disparity against the decimated GT: robust σ (1.4826·MAD, px), and density
    /// (fraction of GT-valid pixels with an estimate).
    pub disparity_noise_px: Option<f64>,
    pub density: Option<f64>,
    pub focal_px: f64,
    pub fov_deg: f64,
    pub camera_height_m: f64,
    pub baseline_m: f64,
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
) -> Result<(GrayImage, GrayImage, Option<Image<f32>>), FidelityError> {
    let (mut l, mut r, mut d) = (
        scene.left.clone(),
        scene.right.clone(),
        scene.disparity_gt.clone(),
    );
    let mut k = factor;
    while k > 1 {
        let step = if k.is_multiple_of(4) { 4 } else { 2 };
        l = decimate_gray(&l, step)?;
        r = decimate_gray(&r, step)?;
        d = d
            .map(|g| decimate_mean_f32(&g, step, 1.0 / step as f32))
            .transpose()?;
        k /= step;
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

fn study_err(scene: &Scene, message: String) -> FidelityError {
    FidelityError::Missing {
        path: scene_path(scene),
        what: message,
    }
}

/// Camera-frame points of a disparity map (NaN = none).
fn camera_points(d: &Image<f32>, calib: &SceneCalib) -> Result<Vec<[f32; 3]>, FidelityError> {
    let cloud = disparity_to_points_camera(d, &calib.rectified_geometry(), None).map_err(|e| {
        FidelityError::Missing {
            path: "disparity".into(),
            what: format!("a valid point cloud ({e})"),
        }
    })?;
    Ok(cloud.points)
}

/// The ground pose: from `camera_height_m`/`tilt_deg` when the calibration has them,
/// else fitted to the ground-truth cloud (RANSAC plane, `parallax-terrain`).
pub fn ground_pose(scene: &Scene) -> Result<GroundFromCamera, FidelityError> {
    let c = &scene.calib;
    if let (Some(h), Some(t)) = (c.camera_height_m, c.tilt_deg) {
        // Through f32, as the map's pose has always been built.
        return GroundFromCamera::from_height_tilt(f64::from(h as f32), f64::from(t as f32))
            .map_err(|e| study_err(scene, format!("a usable camera pose ({e})")));
    }
    let gt = scene.disparity_gt.as_ref().ok_or_else(|| {
        study_err(
            scene,
            "disp0GT (needed to find the ground without camera_height_m/tilt_deg)".into(),
        )
    })?;
    let pts = camera_points(gt, c)?;
    fit_ground_plane(&pts, &GroundFitParams::default())
        .map_err(|e| study_err(scene, format!("a ground plane in the GT cloud ({e})")))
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
) -> Result<TerrainMap, FidelityError> {
    let p = TerrainParams {
        cell_m: cell_m as f32,
        min_points: min_points.unwrap_or(params.min_points),
        ..params.clone()
    };
    let mut mapper = TerrainMapper::new(p).map_err(|e| FidelityError::Setting {
        name: "terrain",
        value: e.to_string(),
        expected: "valid terrain-map options",
    })?;
    Ok(mapper.map(points).clone())
}

/// Robust σ (1.4826 × the upper-median absolute deviation from the upper median) and
/// density of `d` against `gt` (pixels valid in `gt`).
pub fn disparity_noise(d: &Image<f32>, gt: &Image<f32>) -> (Option<f64>, Option<f64>) {
    let mut errs = Vec::new();
    let mut gt_valid = 0usize;
    for (&a, &b) in d.data().iter().zip(gt.data()) {
        if !b.is_finite() {
            continue;
        }
        gt_valid += 1;
        if a.is_finite() {
            errs.push(f64::from(a - b));
        }
    }
    if errs.is_empty() {
        return (None, (gt_valid > 0).then_some(0.0));
    }
    let m = upper_median(&errs);
    let dev: Vec<f64> = errs.iter().map(|e| (e - m).abs()).collect();
    let mad = upper_median(&dev);
    (
        Some(MAD_TO_SIGMA * mad),
        Some(errs.len() as f64 / gt_valid as f64),
    )
}

/// Horizontal field of view of a calibration, degrees: Γ = 2 atan(W / 2f), the inverse of
/// `parallax_design::equations::focal_length_px`.
pub fn fov_deg(c: &SceneCalib) -> f64 {
    2.0 * (c.width as f64 / (2.0 * c.focal_px)).atan().to_degrees()
}

/// Runs the study on one scene.
pub fn study_scene(scene: &Scene, cfg: &FidelityConfig) -> Result<SceneStudy, FidelityError> {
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
            |message| FidelityError::Invalid {
                path: scene_path(scene),
                message,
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
                let mut m = BlockMatcher::new(params).map_err(|e| FidelityError::Setting {
                    name: "matcher",
                    value: e.to_string(),
                    expected: "valid matcher parameters",
                })?;
                let d = m
                    .compute(&left, &right)
                    .map_err(|e| study_err(scene, format!("a matchable pair at {size} ({e})")))?;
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
