//! Straight drives over one rock field: frame k's cameras stand `k·step_m` further
//! forward (ground +y) over the same terrain, with a fresh sensor-noise draw each
//! frame. Each frame is a complete scene in the usual layout whose ground truth
//! (rocks.json, heightGT) is in **that frame's** ground frame; `poses.txt` (TUM) gives
//! the robot base per frame (REP-103: x forward, y left, z up; the origin on the ground
//! under the left camera), so frame 0's truth is the truth of a map fused in the first
//! frame's ground frame.

use std::path::{Path, PathBuf};

use parallax_geometry::{format_tum_poses, RobotPose};
use parallax_image::INVALID_DISPARITY;

use crate::field::{build_field, FieldParams, HeightGrid, Rock, RockField, SampleGrid};
use crate::render::{render_view, Lighting};
use crate::{
    rig_calib, validate, write_scene, RigCamera, Scene, SceneError, SceneParams, ROCK_FOV_FRACTION,
    ROCK_HEIGHT_RANGE_M, ROCK_Y_RANGE_M, SUN_AZIMUTH_DEG, SUN_ELEVATION_DEG,
};

/// The trajectory file of a drive directory.
pub const POSES_FILE: &str = "poses.txt";
/// Frame directories are `frame_000`, `frame_001`, …
pub const DRIVE_FRAME_PREFIX: &str = "frame_";
/// Most frames a drive may have (the noise key holds 2 views per frame in 8 bits).
pub const MAX_DRIVE_FRAMES: usize = 128;
/// Longest step between frames, metres.
pub const MAX_DRIVE_STEP_M: f64 = 2.0;
/// Seconds between frames in `poses.txt`.
const FRAME_PERIOD_S: f64 = 1.0;

/// The field of a drive `drive_m` long: the ground-truth grid and the rocks' forward
/// range extended by the drive, so every frame sees as much terrain ahead as frame 0.
pub(crate) fn build_drive_field(p: &SceneParams, drive_m: f64) -> RockField {
    let forward_m = p.grid_forward_m + drive_m;
    let columns = (2.0 * p.grid_half_width_m / p.grid_cell_m).round() as usize + 1;
    let rows = (forward_m / p.grid_cell_m).round() as usize + 1;
    let geometry = SampleGrid {
        x_min_m: -p.grid_half_width_m,
        y_max_m: forward_m,
        cell_m: p.grid_cell_m,
        columns,
        rows,
    };
    let half_fov_tan = (p.fov_deg.to_radians() / 2.0).tan();
    build_field(&FieldParams {
        seed: p.seed,
        rocks: p.rocks,
        rock_height_m: ROCK_HEIGHT_RANGE_M,
        ground_roughness_m: p.ground_roughness_m,
        geometry,
        rock_y_range_m: (
            ROCK_Y_RANGE_M.0,
            (ROCK_Y_RANGE_M.1 + drive_m).min(forward_m - 1.0),
        ),
        rock_x_per_y: ROCK_FOV_FRACTION * half_fov_tan,
    })
}

/// Renders frame `frame` of a drive: both cameras `forward_m` ahead of the field's
/// origin; the noise is keyed on (seed, 2·frame + view, pixel), so frame 0 is the
/// single-scene render. The truth is moved into this frame's ground frame.
pub(crate) fn render_frame(
    field: &RockField,
    p: &SceneParams,
    frame: usize,
    forward_m: f64,
) -> Scene {
    let mut calib = rig_calib(p);
    let light = Lighting::new(p.seed, SUN_ELEVATION_DEG, SUN_AZIMUTH_DEG);
    let mut left_cam = RigCamera::new(&calib, p.camera_height_m, p.tilt_deg, 0.0);
    let mut right_cam = RigCamera::new(&calib, p.camera_height_m, p.tilt_deg, p.baseline_m);
    left_cam.position_m[1] += forward_m;
    right_cam.position_m[1] += forward_m;
    let key = 2 * frame as u64;
    let (w, h, ss, sigma) = (p.width, p.height, p.supersample, p.noise_sigma);
    let left = render_view(field, &left_cam, w, h, ss, sigma, &light, key);
    let right = render_view(field, &right_cam, w, h, ss, sigma, &light, key + 1);
    let fb = calib.focal_px * p.baseline_m;
    let disparity = left.depth_m.map(|z| {
        if z.is_finite() && z > 0.0 {
            (fb / f64::from(z)) as f32
        } else {
            INVALID_DISPARITY
        }
    });
    let max_d = disparity
        .data()
        .iter()
        .filter(|d| d.is_finite())
        .fold(0.0f32, |a, &b| a.max(b));
    calib.ndisp = ((max_d.ceil() as usize + 1).div_ceil(16) * 16).max(16);
    // Micrometre precision, as the field places them.
    let um = |v: f64| (v * 1e6).round() / 1e6;
    let rocks: Vec<Rock> = field
        .rocks
        .iter()
        .map(|r| Rock {
            y_m: um(r.y_m - forward_m),
            ..r.clone()
        })
        .collect();
    let mut grid: HeightGrid = field.grid.clone();
    grid.geometry.y_max_m -= forward_m;
    Scene {
        name: format!("seed{}", p.seed),
        dir: None,
        left: left.image,
        right: right.image,
        disparity_gt: Some(disparity),
        calib,
        rocks: Some(rocks),
        height_gt: Some(grid),
    }
}

fn drive_param(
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

/// A straight drive of `frames` frames, `step_m` forward a frame, and the robot pose of
/// each (base x forward by `k·step_m`; t = k s). Frame 0 is [`render_scene`](crate::render_scene)'s scene.
pub fn render_drive(
    p: &SceneParams,
    frames: usize,
    step_m: f64,
) -> Result<Vec<(Scene, RobotPose)>, SceneError> {
    validate(p)?;
    drive_param(
        "frames",
        (1..=MAX_DRIVE_FRAMES).contains(&frames),
        frames,
        "1..=128 frames",
    )?;
    drive_param(
        "step_m",
        step_m.is_finite() && (0.0..=MAX_DRIVE_STEP_M).contains(&step_m),
        step_m,
        "a step of 0..=2 m a frame",
    )?;
    let drive_m = step_m * (frames - 1) as f64;
    let field = build_drive_field(p, drive_m);
    (0..frames)
        .map(|k| {
            let forward_m = step_m * k as f64;
            let pose = RobotPose::planar(FRAME_PERIOD_S * k as f64, forward_m, 0.0, 0.0)?;
            let mut scene = render_frame(&field, p, k, forward_m);
            scene.name = format!("{DRIVE_FRAME_PREFIX}{k:03}");
            Ok((scene, pose))
        })
        .collect()
}

/// Writes a drive: `dir/frame_000/…` (each a scene directory) and `dir/poses.txt`.
/// Returns the frame directories.
pub fn write_drive(drive: &[(Scene, RobotPose)], dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    std::fs::create_dir_all(dir).map_err(|source| SceneError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut dirs = Vec::with_capacity(drive.len());
    for (k, (scene, _)) in drive.iter().enumerate() {
        let frame_dir = dir.join(format!("{DRIVE_FRAME_PREFIX}{k:03}"));
        write_scene(scene, &frame_dir)?;
        dirs.push(frame_dir);
    }
    let poses: Vec<RobotPose> = drive.iter().map(|(_, p)| *p).collect();
    let path = dir.join(POSES_FILE);
    let text = format_tum_poses(&poses);
    parallax_image::atomic::write_file_atomically(&path, text.as_bytes()).map_err(|source| {
        SceneError::Io {
            path: path.clone(),
            source,
        }
    })?;
    Ok(dirs)
}
