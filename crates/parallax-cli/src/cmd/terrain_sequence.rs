//! `parallax terrain --sequence DIR`: one map fused over a drive. Each frame folder (the
//! Middlebury layout, sorted by name) is matched and reprojected as a single pair would
//! be, moved through its pose into the first frame's ground frame and Kalman-fused into
//! one `FusedTerrainMap`; the map is written with the single-frame files plus
//! `variance.pfm`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use parallax_geometry::{
    ground_from_ground, read_tum_poses_for_frames, GroundFromCamera, RobotPose,
};
use parallax_image::write_pfm;
use parallax_lab::terrain_input::camera_cloud_from_pair;
use parallax_matcher::Algorithm;
use parallax_stereo::{source::load_pair, EngineConfig};
use parallax_terrain::{
    FusedTerrainMap, FusionParams, GridGeometry, HeightVariance, Layer, StereoErrorModel,
    StereoHeightNoise,
};

use super::terrain::Args;
use crate::args::pair::load_optional_calibration;

use parallax_pipeline::{
    Sequence, FRAME_CALIB as CALIB, FRAME_LEFT as LEFT, FRAME_RIGHT as RIGHT,
    SEQUENCE_POSES as POSES,
};

/// The frame folders of `dir` (the one listing `parallax run` uses too).
fn frame_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    Sequence::frame_dirs(dir).with_context(|| format!("--sequence {}", dir.display()))
}

/// The fused map's grid: the `--extent-m` grid (in the first frame's ground frame) grown
/// by how far the drive goes, so every frame's view of `--extent-m` fits: forward by
/// the largest forward, backward by the largest backward and on both sides by the
/// largest sideways offset of a frame's ground origin from the first frame's (a drive
/// that turns away needs a larger `--extent-m`).
fn drive_grid(args: &Args, poses: &[RobotPose]) -> anyhow::Result<GridGeometry> {
    anyhow::ensure!(!poses.is_empty(), "no poses");
    parallax_pipeline::drive_grid(&args.map.params(), poses)
        .context("the drive's grid (--cell-m/--extent-m and the poses' extent)")
}

pub fn run(args: &Args, dir: &Path) -> anyhow::Result<()> {
    if args.overlay || args.fit_ground || args.disparity.is_some() {
        bail!("--sequence takes each frame's pair: drop --overlay, --fit-ground and --disparity");
    }
    let Some(pose) = args.pose.pose_if_both()? else {
        bail!("--sequence needs --camera-height-m and --tilt-deg (the cameras' mount over the ground)");
    };
    let ground_from_camera = GroundFromCamera::from_pose(&pose)?;
    let frames = frame_dirs(dir)?;
    let poses_path = args.poses.clone().unwrap_or_else(|| dir.join(POSES));
    let poses = read_tum_poses_for_frames(&poses_path, frames.len()).with_context(|| {
        format!(
            "--poses {} for the {} frame folders of {}",
            poses_path.display(),
            frames.len(),
            dir.display()
        )
    })?;
    let mut render = args.map.render_options()?;
    render.caption = Some(format!(
        "Parallax map fused over the drive {} (first frame's ground frame): Parallax {} disparity",
        dir.display(),
        args.matcher.params(Algorithm::Sgm).algorithm.display_name()
    ));
    args.map.mapper()?; // the options, checked with their flags' names
    let geometry = drive_grid(args, &poses)?;
    render
        .image_size(&geometry)
        .with_context(|| format!("--px-per-cell {}", args.map.px_per_cell))?;
    let mut fused =
        FusedTerrainMap::with_geometry(args.map.params(), geometry, FusionParams::default())?;
    let config = EngineConfig {
        matcher: args.matcher.params(Algorithm::Sgm),
        alpha: args.preprocess.alpha(),
        cloud_intensity: false,
        ..EngineConfig::default()
    };
    let start = Instant::now();
    let mut first_known = None;
    for (k, (frame, robot)) in frames.iter().zip(&poses).enumerate() {
        let t0 = Instant::now();
        let calib_path = frame.join(CALIB);
        let calib = load_optional_calibration(std::slice::from_ref(&calib_path), None)?
            .with_context(|| format!("{}: no calibration", calib_path.display()))?;
        let pair = load_pair(
            &frame.join(LEFT),
            &frame.join(RIGHT),
            Some(&calib),
            args.preprocess.decimate,
        )
        .with_context(|| format!("frame {}", frame.display()))?;
        let cam = camera_cloud_from_pair(&pair, config.clone())
            .with_context(|| format!("frame {}", frame.display()))?;
        let model = StereoErrorModel {
            focal_px: cam.geometry.f_px,
            baseline_m: cam.geometry.baseline_m,
            disparity_sigma_px: args.map.matcher_sigma_px(),
        };
        let noise =
            StereoHeightNoise::new(&model, &ground_from_camera).context("--disparity-sigma-px")?;
        let mut points = cam.points;
        ground_from_camera.apply_in_place(&mut points);
        let map_from_frame = ground_from_ground(&poses[0], robot);
        let stats = fused.integrate(&points, HeightVariance::Stereo(&noise), &map_from_frame)?;
        if k == 0 {
            first_known = Some(fused.evaluate().class_counts().known());
        }
        eprintln!(
            "frame {}/{} {}: {} points in the map, cells {} new, {} fused, {} replaced, {} rejected ({:.0} ms)",
            k + 1,
            frames.len(),
            frame.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            stats.points_binned,
            stats.cells_new,
            stats.cells_fused,
            stats.cells_replaced,
            stats.cells_rejected,
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    let files = fused.write_files(&args.out, &render)?;
    let map = fused.last_map();
    let g = map.geometry();
    let c = map.class_counts();
    outln!(
        "fused map: {} frames, {}x{} cells of {} m (x {:.2}..{:.2} m, y {:.2}..{:.2} m, first frame's ground frame)",
        frames.len(),
        g.cols,
        g.rows,
        g.cell_m,
        g.x_min_m,
        g.x_max_m(),
        g.y_min_m,
        g.y_max_m()
    );
    outln!(
        "cells:       safe {}, somewhat safe {}, unsafe {}, unknown {} (known {}; first frame alone {})",
        c.safe,
        c.somewhat_safe,
        c.r#unsafe,
        c.unknown,
        c.known(),
        first_known.unwrap_or(0)
    );
    outln!("total:       {:.2} s", start.elapsed().as_secs_f64());
    if args.all_layers {
        for layer in Layer::ALL {
            let path = args.out.join(format!("layer-{}.pfm", layer.name()));
            write_pfm(&path, &map.layer_image(layer))?;
        }
        outln!("wrote {}/layer-*.pfm", args.out.display());
    }
    outln!(
        "wrote {} (+ goodness.pfm, elevation.pfm, count.pfm, map.json, {})",
        files.map.png.display(),
        files.variance_pfm.display()
    );
    Ok(())
}
