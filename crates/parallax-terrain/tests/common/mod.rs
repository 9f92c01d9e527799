//! Helpers shared by the terrain tests and its benchmark.
#![allow(dead_code)] // each user takes its own subset

use parallax_geometry::GroundFromCamera;
use parallax_terrain::{FusedTerrainMap, FusionParams, TerrainParams};

/// A deterministic uniform generator on [0, 1) (a 64-bit LCG from `seed`; 24 bits a draw).
pub fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Hyperion's camera: 1.44 m up, looking 15° down; 320x240 with a 62.6° field of view.
pub const CAMERA_HEIGHT_M: f32 = 1.44;
pub const TILT_DEG: f32 = 15.0;
pub const FOV_DEG: f32 = 62.6;

/// The organised ground cloud of a `width x height` camera over gently bumpy ground
/// (pixels above the horizon are NaN, as an organised stereo cloud has them).
pub fn frame_cloud(width: usize, height: usize) -> Vec<[f32; 3]> {
    let f = width as f32 / (2.0 * (FOV_DEG.to_radians() / 2.0).tan());
    let (cx, cy) = (width as f32 / 2.0, height as f32 / 2.0);
    let t = GroundFromCamera::from_height_tilt(f64::from(CAMERA_HEIGHT_M), f64::from(TILT_DEG))
        .unwrap();
    let mut out = Vec::with_capacity(width * height);
    for v in 0..height {
        for u in 0..width {
            let ray = [(u as f32 - cx) / f, (v as f32 - cy) / f, 1.0];
            let g = t.apply_f32(ray);
            let drop = CAMERA_HEIGHT_M - g[2]; // metres fallen per unit of ray
            if drop <= 1e-3 {
                out.push([f32::NAN; 3]);
                continue;
            }
            let s = CAMERA_HEIGHT_M / drop;
            let (x, y) = (g[0] * s, g[1] * s);
            let bump = 0.05 * (x * 3.0).sin() * (y * 2.0).cos();
            out.push([x, y, bump]);
        }
    }
    out
}

/// A fused map over the default grid with the default fusion options and `window_m`.
pub fn fused_map(window_m: Option<f32>) -> FusedTerrainMap {
    let fusion = FusionParams {
        window_m,
        ..FusionParams::default()
    };
    FusedTerrainMap::new(TerrainParams::default(), fusion).unwrap()
}

/// A 1 m × 1 m patch of floor at height `z` (cols 28-35, rows 56-63), 16 points a cell.
pub fn patch(z: f32) -> Vec<[f32; 3]> {
    (0..32 * 32)
        .map(|i| {
            [
                (i % 32) as f32 * 0.03125 - 0.49,
                (i / 32) as f32 * 0.03125 + 2.01,
                z,
            ]
        })
        .collect()
}

/// The height noise of a stereo pair (`focal_px`, `baseline_m`, sub-pixel noise `sigma_px`)
/// mounted as Hyperion's camera: 1.44 m up, 15° down.
pub fn stereo_noise(
    focal_px: f64,
    baseline_m: f64,
    sigma_px: f64,
) -> parallax_terrain::StereoHeightNoise {
    let model = parallax_terrain::StereoErrorModel {
        focal_px,
        baseline_m,
        disparity_sigma_px: sigma_px,
    };
    // CAMERA_HEIGHT_M and TILT_DEG, in f64 as given
    let pose = GroundFromCamera::from_height_tilt(1.44, 15.0).unwrap();
    parallax_terrain::StereoHeightNoise::new(&model, &pose).unwrap()
}

/// One stereo frame's points mapped with `params`, their heights' variance from `noise`.
pub fn stereo_map(
    points: &[[f32; 3]],
    params: TerrainParams,
    noise: &parallax_terrain::StereoHeightNoise,
) -> parallax_terrain::TerrainMap {
    let mut mapper = parallax_terrain::TerrainMapper::new(params).unwrap();
    mapper
        .map_with_variance(points, parallax_terrain::HeightVariance::Stereo(noise))
        .unwrap()
        .clone()
}

/// The unsafe and the unknown cells whose centres lie in x ∈ [x.0, x.1), y ∈ [y.0, y.1).
pub fn classes_in(
    map: &parallax_terrain::TerrainMap,
    x: (f32, f32),
    y: (f32, f32),
) -> (usize, usize) {
    use parallax_terrain::CellClass;
    let g = map.geometry();
    let (mut unsafe_cells, mut unknown) = (0, 0);
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (cx, cy) = g.cell_centre(col, row);
            if !(x.0..x.1).contains(&cx) || !(y.0..y.1).contains(&cy) {
                continue;
            }
            match map.class(col, row) {
                CellClass::Unsafe => unsafe_cells += 1,
                CellClass::Unknown => unknown += 1,
                _ => {}
            }
        }
    }
    (unsafe_cells, unknown)
}

/// Every pixel (u, v) of a 640x480 camera of focal `focal_px` (principal point at the
/// centre), mounted as Hyperion's (1.44 m, 15° down), that sees level ground, with its
/// ground point ray-cast exactly (camera frame: x right, y down, z forward).
pub fn level_ground_pixels(focal_px: f64) -> Vec<((usize, usize), [f32; 3])> {
    let (h_m, tilt_deg) = (1.44f64, 15.0f64); // CAMERA_HEIGHT_M, TILT_DEG in f64
    let t = GroundFromCamera::from_height_tilt(h_m, tilt_deg).unwrap();
    let (c, s) = (tilt_deg.to_radians().cos(), tilt_deg.to_radians().sin());
    let mut pts = Vec::new();
    for v in 0..480 {
        for u in 0..640 {
            let d = [
                (u as f64 - 319.5) / focal_px,
                (v as f64 - 239.5) / focal_px,
                1.0,
            ];
            // Ground height H − y_c cos θ − z_c sin θ = 0 along the ray s·d.
            let down = d[1] * c + d[2] * s;
            if down <= 0.0 {
                continue;
            }
            let k = h_m / down;
            let p = t.apply_f32([(k * d[0]) as f32, (k * d[1]) as f32, (k * d[2]) as f32]);
            pts.push(((u, v), p));
        }
    }
    pts
}
