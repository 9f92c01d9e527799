//! Points and maps of the study: disparity → camera-frame → ground-frame points, the true
//! height grid as points, the maps of both (with each measured point's height variance
//! when a noise model is given), and the matcher's disparity noise against the truth.

use parallax_bench::stats::upper_median;
use parallax_geometry::GroundFromCamera;
use parallax_image::Image;
use parallax_scene::{HeightGrid, SceneCalib};
use parallax_stereo::disparity_to_points_camera;
use parallax_terrain::{
    HeightVariance, StereoHeightNoise, TerrainMap, TerrainMapper, TerrainParams,
};

use crate::LabError;

/// Robust σ from the median absolute deviation of a normal distribution.
const MAD_TO_SIGMA: f64 = 1.4826;

/// Camera-frame points of a disparity map (NaN = none).
pub fn camera_points(d: &Image<f32>, calib: &SceneCalib) -> Result<Vec<[f32; 3]>, LabError> {
    let cloud =
        disparity_to_points_camera(d, &calib.rectified_geometry(), None).map_err(|source| {
            LabError::StereoAt {
                what: "disparity: missing a valid point cloud".into(),
                source,
            }
        })?;
    Ok(cloud.points)
}

/// The finite camera-frame points moved into the ground frame.
pub fn ground_points(camera: &[[f32; 3]], pose: &GroundFromCamera) -> Vec<[f32; 3]> {
    camera
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .map(|&p| pose.apply_f32(p))
        .collect()
}

/// One ground-frame point per sample of a true height grid.
pub fn height_points(h: &HeightGrid) -> Vec<[f32; 3]> {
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

/// The map of `points` with `params` at `cell_m` (and `min_points` when given).
pub fn map_of(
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

/// The measured map of `points` at `cell_m`, with each point's height variance from
/// `noise` when given.
pub fn measured_map(
    params: &TerrainParams,
    cell_m: f64,
    points: &[[f32; 3]],
    noise: Option<&StereoHeightNoise>,
) -> Result<TerrainMap, LabError> {
    let Some(noise) = noise else {
        return map_of(params, cell_m, points, None);
    };
    let p = TerrainParams {
        cell_m: cell_m as f32,
        ..params.clone()
    };
    let mut mapper = TerrainMapper::new(p).map_err(|e| {
        LabError::context(
            "invalid scene parameter terrain (expected valid terrain-map options)",
            e,
        )
    })?;
    Ok(mapper
        .map_with_variance(points, HeightVariance::Stereo(noise))?
        .clone())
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
