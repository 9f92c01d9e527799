//! `parallax-scene` owns synthetic stereo scenes with exact ground truth: a rock
//! field (fBm ground plus rocks of known position, radius and height) rendered by
//! ray casting from a Hyperion-like rectified stereo rig, written to and read from
//! the Middlebury 2014 / ETH3D directory layout. The terrain-fidelity study that
//! scores maps built from these scenes against their truth is `parallax_lab::fidelity`.

mod camera;
mod drive;
mod error;
mod field;
mod io;
pub mod noise;
mod render;
mod scene;
pub mod texture;

pub use camera::{focal_from_fov, RigCamera, SceneCalib};
pub use drive::{
    render_drive, write_drive, DRIVE_FRAME_PREFIX, MAX_DRIVE_FRAMES, MAX_DRIVE_STEP_M, POSES_FILE,
};
pub use error::SceneError;
pub use field::{build_field, FieldParams, HeightGrid, Rock, RockField, SampleGrid};
pub use io::{calib_text, load_kitti_scene, load_scene, parse_calib, write_scene};
pub use render::{render_view, Hit, Lighting, View};
pub use scene::{
    Scene, CALIB_FILE, DISPARITY_FILE, HEIGHT_FILE, HEIGHT_META_FILE, LEFT_FILE, RIGHT_FILE,
    ROCKS_FILE,
};

/// Hyperion's rig (paper Section 5 / SPEC: Γ = 62.6°, H = 1.44 m, b = 0.20 m), re-exported
/// from its one home, `parallax-design`'s presets.
pub use parallax_design::presets::{
    HYPERION_BASELINE_M, HYPERION_CAMERA_HEIGHT_M, HYPERION_FOV_DEG,
};
/// Default downward pitch of the rig.
pub const DEFAULT_TILT_DEG: f64 = 25.0;
/// Default rock count and the range of rock heights (the paper's obstacles were 10-30 cm).
pub const DEFAULT_ROCKS: usize = 15;
pub const ROCK_HEIGHT_RANGE_M: (f64, f64) = (0.05, 0.45);
/// Default ground undulation bound ("a few cm") and sensor noise (grey levels).
pub const DEFAULT_ROUGHNESS_M: f64 = 0.03;
pub const DEFAULT_NOISE_SIGMA: f64 = 1.5;
/// Ground-truth grid: cell, half-width and forward extent.
pub const DEFAULT_GRID_CELL_M: f64 = 0.01;
pub const GRID_HALF_WIDTH_M: f64 = 6.0;
pub const GRID_FORWARD_M: f64 = 12.0;
/// Rocks are placed between these forward distances, within this fraction of the
/// field of view's half-width.
pub const ROCK_Y_RANGE_M: (f64, f64) = (1.6, 9.0);
pub(crate) const ROCK_FOV_FRACTION: f64 = 0.85;
/// Sun elevation and azimuth (from +y towards +x).
pub const SUN_ELEVATION_DEG: f64 = 40.0;
pub const SUN_AZIMUTH_DEG: f64 = -35.0;

/// Everything that decides a rendered scene. Same parameters, same bytes.
#[derive(Clone, Debug)]
pub struct SceneParams {
    pub seed: u64,
    pub width: usize,
    pub height: usize,
    /// Horizontal field of view (Γ).
    pub fov_deg: f64,
    pub tilt_deg: f64,
    pub camera_height_m: f64,
    pub baseline_m: f64,
    pub rocks: usize,
    /// Gaussian sensor noise, grey levels (σ).
    pub noise_sigma: f64,
    /// Bound on the ground's fBm undulation (0 = flat plane).
    pub ground_roughness_m: f64,
    /// Samples per pixel side (odd; the centre sample is the pixel-centre ray).
    pub supersample: usize,
    pub grid_cell_m: f64,
    pub grid_half_width_m: f64,
    pub grid_forward_m: f64,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            seed: 1,
            width: 640,
            height: 480,
            fov_deg: HYPERION_FOV_DEG,
            tilt_deg: DEFAULT_TILT_DEG,
            camera_height_m: HYPERION_CAMERA_HEIGHT_M,
            baseline_m: HYPERION_BASELINE_M,
            rocks: DEFAULT_ROCKS,
            noise_sigma: DEFAULT_NOISE_SIGMA,
            ground_roughness_m: DEFAULT_ROUGHNESS_M,
            supersample: 3,
            grid_cell_m: DEFAULT_GRID_CELL_M,
            grid_half_width_m: GRID_HALF_WIDTH_M,
            grid_forward_m: GRID_FORWARD_M,
        }
    }
}

fn check(
    name: &'static str,
    ok: bool,
    value: impl ToString,
    expected: &'static str,
) -> Result<(), SceneError> {
    if ok {
        Ok(())
    } else {
        Err(SceneError::Param {
            name,
            value: value.to_string(),
            expected,
        })
    }
}

pub(crate) fn validate(p: &SceneParams) -> Result<(), SceneError> {
    check(
        "width",
        (8..=8192).contains(&p.width),
        p.width,
        "8..=8192 pixels",
    )?;
    check(
        "height",
        (8..=8192).contains(&p.height),
        p.height,
        "8..=8192 pixels",
    )?;
    check(
        "fov_deg",
        p.fov_deg > 1.0 && p.fov_deg < 170.0,
        p.fov_deg,
        "a field of view in (1, 170) degrees",
    )?;
    check(
        "tilt_deg",
        p.tilt_deg > 0.5 && p.tilt_deg < 89.0,
        p.tilt_deg,
        "a downward pitch in (0.5, 89) degrees",
    )?;
    check(
        "camera_height_m",
        p.camera_height_m > 0.6 && p.camera_height_m < 20.0,
        p.camera_height_m,
        "a height in (0.6, 20) m above the rocks",
    )?;
    check(
        "baseline_m",
        p.baseline_m > 0.0 && p.baseline_m < 5.0,
        p.baseline_m,
        "a baseline in (0, 5) m",
    )?;
    check("rocks", p.rocks <= 500, p.rocks, "at most 500 rocks")?;
    check(
        "noise_sigma",
        p.noise_sigma >= 0.0 && p.noise_sigma <= 64.0,
        p.noise_sigma,
        "0..=64 grey levels",
    )?;
    check(
        "ground_roughness_m",
        (0.0..=0.2).contains(&p.ground_roughness_m),
        p.ground_roughness_m,
        "0..=0.2 m",
    )?;
    check(
        "supersample",
        (1..=7).contains(&p.supersample) && p.supersample % 2 == 1,
        p.supersample,
        "1, 3, 5 or 7",
    )?;
    check(
        "grid_cell_m",
        p.grid_cell_m >= 0.002 && p.grid_cell_m <= 0.1,
        p.grid_cell_m,
        "0.002..=0.1 m",
    )?;
    let cells = (2.0 * p.grid_half_width_m / p.grid_cell_m) * (p.grid_forward_m / p.grid_cell_m);
    check(
        "grid_forward_m",
        p.grid_forward_m > 2.0 && p.grid_half_width_m > 1.0 && cells < 1.0e8,
        p.grid_forward_m,
        "a grid of > 2 m x 2 m and < 1e8 cells",
    )?;
    Ok(())
}

/// Calibration of the rendered rig (left camera centred; an ideal rectified pair).
pub fn rig_calib(p: &SceneParams) -> SceneCalib {
    SceneCalib {
        width: p.width,
        height: p.height,
        focal_px: focal_from_fov(p.width, p.fov_deg),
        cx_px: p.width as f64 / 2.0 - 0.5,
        cy_px: p.height as f64 / 2.0 - 0.5,
        doffs_px: 0.0,
        baseline_m: p.baseline_m,
        ndisp: 0,
        camera_height_m: Some(p.camera_height_m),
        tilt_deg: Some(p.tilt_deg),
    }
}

/// Renders a rock field: the field, both views, the exact disparity of the left
/// view's pixel centres (f·b/Z), and the rocks and height grid as ground truth.
/// The first frame of [`render_drive`] is this scene, byte for byte.
pub fn render_scene(p: &SceneParams) -> Result<Scene, SceneError> {
    validate(p)?;
    let field = drive::build_drive_field(p, 0.0);
    Ok(drive::render_frame(&field, p, 0, 0.0))
}

/// Width × height of the built-in scene's fast settings: 2 cm grid, 8 m forward,
/// one sample per pixel.
const BUILTIN_GRID_CELL_M: f64 = 0.02;
const BUILTIN_FORWARD_M: f64 = 9.0;
const BUILTIN_HALF_WIDTH_M: f64 = 4.5;
const BUILTIN_SEED: u64 = 2002;

/// Parameters of the built-in scene at a given size (seed 2002, Hyperion's rig).
pub fn builtin_params(width: usize, height: usize) -> SceneParams {
    SceneParams {
        seed: BUILTIN_SEED,
        width,
        height,
        rocks: 10,
        supersample: 1,
        grid_cell_m: BUILTIN_GRID_CELL_M,
        grid_forward_m: BUILTIN_FORWARD_M,
        grid_half_width_m: BUILTIN_HALF_WIDTH_M,
        ..SceneParams::default()
    }
}

/// A small built-in rock-field scene, cheap to render (320x240 in well under a
/// second), for benchmarks and demos that need a stereo pair and its calibration.
pub fn builtin_scene(width: usize, height: usize) -> Result<Scene, SceneError> {
    let mut s = render_scene(&builtin_params(width, height))?;
    s.name = "builtin".to_string();
    Ok(s)
}
