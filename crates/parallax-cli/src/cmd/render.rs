//! `parallax render`: a synthetic rock field with exact ground truth, written in the
//! Middlebury 2014 / ETH3D layout (see `parallax-scene`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use parallax_scene::{render_drive, render_scene, write_drive, write_scene, SceneParams};

/// Render a rock field seen by a Hyperion-like stereo rig and write im0.png, im1.png,
/// disp0GT.pfm (exact disparity of the left pixel centres, f·b/Z), calib.txt (Middlebury
/// 2014 keys plus camera_height_m and tilt_deg), rocks.json and heightGT.pfm/.json
/// (the true height field, ground frame: x right, y forward, z up, origin below the
/// left camera). The same seed gives the same bytes.
///
/// With --frames N: a straight drive over one field, the cameras --step-m further forward
/// each frame, a fresh sensor-noise draw per frame, written as OUT/frame_000 … (each a
/// scene as above, its truth in that frame's ground frame, so frame_000's truth is the
/// truth of a map fused in the first frame's ground frame) and OUT/poses.txt (TUM
/// `t x y z qx qy qz qw`, the robot base in odom, REP-103: x forward). The field's truth
/// grid and rocks reach (N−1)·step further forward. Feed it to `parallax terrain --sequence OUT`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Seed of everything random (rocks, ground, texture, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 640)]
    pub width: usize,
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    /// Horizontal field of view Γ, degrees.
    #[arg(long, default_value_t = parallax_scene::HYPERION_FOV_DEG)]
    pub fov_deg: f64,
    /// Downward pitch of the rig, degrees.
    #[arg(long, default_value_t = parallax_scene::DEFAULT_TILT_DEG)]
    pub tilt_deg: f64,
    /// Height H of the left camera above the ground origin, metres.
    #[arg(long, default_value_t = parallax_scene::HYPERION_CAMERA_HEIGHT_M)]
    pub camera_height_m: f64,
    /// Stereo baseline b, metres.
    #[arg(long, default_value_t = parallax_scene::HYPERION_BASELINE_M)]
    pub baseline_m: f64,
    /// Number of rocks (heights 5-45 cm).
    #[arg(long, default_value_t = parallax_scene::DEFAULT_ROCKS)]
    pub rocks: usize,
    /// Gaussian sensor noise σ, grey levels.
    #[arg(long, default_value_t = parallax_scene::DEFAULT_NOISE_SIGMA)]
    pub noise_sigma: f64,
    /// Bound of the ground's undulation, metres (0 = a flat plane).
    #[arg(long, default_value_t = parallax_scene::DEFAULT_ROUGHNESS_M)]
    pub roughness_m: f64,
    /// Anti-aliasing samples per pixel side (odd: 1, 3, 5, 7).
    #[arg(long, default_value_t = 3)]
    pub supersample: usize,
    /// Cell of the ground-truth height grid, metres.
    #[arg(long, default_value_t = parallax_scene::DEFAULT_GRID_CELL_M)]
    pub grid_cell_m: f64,
    /// Render a straight drive of this many frames (1..=128) into OUT/frame_NNN.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Forward step between frames of a drive, metres (0..=2).
    #[arg(long, default_value_t = 0.5, requires = "frames")]
    pub step_m: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let params = SceneParams {
        seed: args.seed,
        width: args.width,
        height: args.height,
        fov_deg: args.fov_deg,
        tilt_deg: args.tilt_deg,
        camera_height_m: args.camera_height_m,
        baseline_m: args.baseline_m,
        rocks: args.rocks,
        noise_sigma: args.noise_sigma,
        ground_roughness_m: args.roughness_m,
        supersample: args.supersample,
        grid_cell_m: args.grid_cell_m,
        ..SceneParams::default()
    };
    if let Some(frames) = args.frames {
        return run_drive(&args, &params, frames);
    }
    let start = Instant::now();
    let scene = render_scene(&params).context("rendering the scene")?;
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    write_scene(&scene, &args.out)
        .with_context(|| format!("writing the scene to {}", args.out.display()))?;
    let rocks = scene.rocks.as_ref().map_or(0, Vec::len);
    outln!(
        "rendered seed {} ({}x{}, {} rocks, f = {:.2} px, b = {} m, ndisp {}) in {:.0} ms -> {}",
        args.seed,
        args.width,
        args.height,
        rocks,
        scene.calib.focal_px,
        args.baseline_m,
        scene.calib.ndisp,
        render_ms,
        args.out.display()
    );
    Ok(())
}

fn run_drive(args: &Args, params: &SceneParams, frames: usize) -> anyhow::Result<()> {
    let start = Instant::now();
    let drive = render_drive(params, frames, args.step_m).context("rendering the drive")?;
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    let dirs = write_drive(&drive, &args.out)
        .with_context(|| format!("writing the drive to {}", args.out.display()))?;
    let rocks = drive
        .first()
        .and_then(|(s, _)| s.rocks.as_ref())
        .map_or(0, Vec::len);
    outln!(
        "rendered seed {} drive: {} frames of {}x{}, {} m a frame, {} rocks in {:.0} ms -> {} (frame_000..frame_{:03}, poses.txt)",
        args.seed,
        dirs.len(),
        args.width,
        args.height,
        args.step_m,
        rocks,
        render_ms,
        args.out.display(),
        dirs.len().saturating_sub(1)
    );
    Ok(())
}
