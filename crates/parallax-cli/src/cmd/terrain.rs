//! `parallax terrain`: the Stereo Mapper (paper Section 7.2) on a PLY cloud or a calibrated
//! stereo pair — a 2.5-D grid with goodness, written as `map.png`, `goodness.pfm`,
//! `elevation.pfm`, `count.pfm` and `map.json` (see `crates/parallax-terrain/README.md`).

use parallax_matcher::Algorithm;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use parallax_geometry::GroundFromCamera;
use parallax_image::{save_rgb_png, write_pfm};
use parallax_lab::terrain_input::{
    camera_cloud_from_disparity, camera_cloud_from_pair, check_swapped, CameraCloud,
};
use parallax_stereo::cloud::CloudFrame;
use parallax_stereo::{read_ply_in_frame, source::load_pair, EngineConfig};
use parallax_terrain::{
    fit_ground_plane, overlay_classes, with_class_legend, write_map_files, GroundFitParams,
    HeightVariance, Layer, StereoErrorModel, StereoHeightNoise,
};

use crate::args::matcher::MatcherArgs;
use crate::args::pair::load_optional_calibration;
use crate::args::pose::PoseArgs;
use crate::args::preprocess::PreprocessArgs;
use crate::args::terrain_map::TerrainMapArgs;

/// Arguments of `parallax terrain`.
///
/// Input is either a PLY cloud (`--cloud`; in the ground frame, or in the camera frame
/// with --camera-height-m/--tilt-deg) or a rectified/calibrated pair (`--left --right
/// --calib --camera-height-m --tilt-deg`), matched by the stereo engine. `--disparity`
/// replaces matching by a given disparity map (e.g. a dataset's ground truth).
///
/// Goodness per cell = 1 − max(slope/max-slope, roughness/max-roughness, step/max-step),
/// each term clamped to [0, 1], from a plane fitted over a patch of --patch-m around the
/// cell; cells with fewer than --min-points points are unknown. With stereo input each
/// point carries a height variance (σ_Z = Z²·σ_d/(f·b) along its ray, σ_d =
/// --disparity-sigma-px): a cell is unsafe only when its step, slope or roughness exceeds
/// the limit by more than --uncertainty-sigmas of its own uncertainty, and unknown when
/// that uncertainty is too large to decide (--undecided-fraction).
///
/// `--sequence DIR` fuses a drive into one map: DIR holds one folder per frame (im0.png,
/// im1.png, calib.txt; sorted by name, as `parallax render --frames` writes) and the
/// poses (`--poses`, default DIR/poses.txt: TUM `t x y z qx qy qz qw`, one line per
/// frame, `#` comments; the robot base in odom, REP-103 x forward, y left, z up, the
/// base origin on the ground under the left camera). Each frame's points are folded into
/// one map in the FIRST frame's ground frame (per-cell Kalman height and variance with a
/// 3σ outlier gate); the files are the single-frame ones plus variance.pfm (fused height
/// variance, m²). The grid is --extent-m grown by the drive: forward by the farthest
/// frame, sideways by the largest lateral offset on both sides (so an 8-frame drive of
/// 0.5 m a frame needs nothing set; a drive that turns needs a wider --extent-m).
/// A progress line per frame goes to stderr.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["cloud", "left", "sequence"])))]
pub struct Args {
    /// PLY point cloud (from `parallax cloud`). Its `comment frame` line says the frame;
    /// a camera-frame cloud needs --camera-height-m and --tilt-deg (or --fit-ground).
    #[arg(long, conflicts_with_all = ["left", "right", "calib", "disparity", "sequence"])]
    pub cloud: Option<PathBuf>,
    /// The frame of a --cloud whose file has no `comment frame` line (a file that names
    /// another frame is an error): camera-optical (x right, y down, z forward), ground
    /// (x right, y forward, z up) or ground-rep103 (x forward, y left, z up).
    #[arg(long, value_enum, requires = "cloud")]
    pub cloud_frame: Option<CloudFrameArg>,
    /// A drive: one folder per frame (Middlebury layout), fused into one map (see above).
    #[arg(long, conflicts_with_all = ["left", "right", "calib", "disparity"])]
    pub sequence: Option<PathBuf>,
    /// The drive's poses, TUM format, one per frame folder (default DIR/poses.txt).
    #[arg(long, requires = "sequence")]
    pub poses: Option<PathBuf>,
    /// Left image of the pair.
    #[arg(long, requires = "calib")]
    pub left: Option<PathBuf>,
    /// Right image of the pair (not needed with --disparity).
    #[arg(long, requires = "left")]
    pub right: Option<PathBuf>,
    /// Calibration of the pair (one file, or LEFT.yaml,RIGHT.yaml).
    #[arg(long, value_delimiter = ',', requires = "left")]
    pub calib: Vec<PathBuf>,
    /// Cameras of a KITTI calibration file, LEFT,RIGHT (0,1 grey, the default; 2,3 colour).
    #[arg(long, value_parser = crate::args::pair::parse_cameras, requires = "calib")]
    pub cameras: Option<(u8, u8)>,
    /// Use this disparity map of the (already rectified) left image instead of matching:
    /// PFM (px, inf = none) or 16-bit KITTI PNG (d·256, 0 = none).
    #[arg(long, requires = "left")]
    pub disparity: Option<PathBuf>,
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Find the ground plane in the cloud (RANSAC) instead of --camera-height-m and
    /// --tilt-deg; also removes roll. For hand-held data with unknown mounting.
    #[arg(long, conflicts_with_all = ["camera_height_m", "tilt_deg"])]
    pub fit_ground: bool,
    #[command(flatten)]
    pub map: TerrainMapArgs,
    /// Also write DIR/overlay.png: the classes over the left image (pair input only).
    #[arg(long)]
    pub overlay: bool,
    /// Also write every layer as DIR/layer-NAME.pfm (count, min, max, elevation,
    /// variance, slope, roughness, step, goodness).
    #[arg(long)]
    pub all_layers: bool,
    #[command(flatten)]
    pub preprocess: PreprocessArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

fn pair_cloud(args: &Args, left: &Path) -> anyhow::Result<CameraCloud> {
    let calib = load_optional_calibration(&args.calib, args.cameras)?
        .context("--left needs --calib (the pair's calibration)")?;
    if let Some(disparity) = &args.disparity {
        if args.preprocess.decimate != 1 {
            bail!(
                "--decimate is not supported with --disparity (give a disparity of the full image)"
            );
        }
        let name = args.calib[0].display().to_string();
        return Ok(camera_cloud_from_disparity(left, disparity, &calib, &name)?);
    }
    let right = args
        .right
        .as_ref()
        .context("--right is required unless --disparity is given")?;
    let pair = load_pair(left, right, Some(&calib), args.preprocess.decimate)?;
    crate::diagnose::warn_if_calibration_misfits(&pair);
    let config = EngineConfig {
        matcher: args.matcher.params_for_maps(Algorithm::Sgm),
        alpha: args.preprocess.alpha(),
        cloud_intensity: false,
        ..EngineConfig::default()
    };
    let cloud = camera_cloud_from_pair(&pair, config.clone())?;
    if let Some(check) = check_swapped(&pair, config, &cloud.points)? {
        crate::diagnose::warn_if_swapped(&check);
    }
    Ok(cloud)
}

fn camera_pose(args: &Args, points: &[[f32; 3]]) -> anyhow::Result<GroundFromCamera> {
    if args.fit_ground {
        let pose = fit_ground_plane(points, &GroundFitParams::default())
            .context("cannot find the ground plane in the cloud")?;
        outln!(
            "ground plane fitted: camera {:.3} m above it, tilted {:.2} deg down",
            pose.camera_height_m(),
            pose.tilt_deg()
        );
        crate::diagnose::warn_if_ground_fit_implausible(pose.camera_height_m(), pose.tilt_deg());
        return Ok(pose);
    }
    match args.pose.pose_if_both()? {
        Some(pose) => Ok(GroundFromCamera::from_pose(&pose)?),
        None => bail!(
            "a camera-frame cloud needs --camera-height-m and --tilt-deg (or --fit-ground) to reach the ground frame"
        ),
    }
}

/// `--cloud-frame`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CloudFrameArg {
    CameraOptical,
    Ground,
    GroundRep103,
}

impl CloudFrameArg {
    fn frame(self) -> CloudFrame {
        match self {
            Self::CameraOptical => CloudFrame::CameraOptical,
            Self::Ground => CloudFrame::Ground,
            Self::GroundRep103 => CloudFrame::GroundRep103,
        }
    }
}

/// What made the map, for its picture: the input and, for a pair, the matcher.
fn caption(args: &Args) -> String {
    // the file with its folder: KITTI's left image and disparity share a file name
    let name = |p: &Path| {
        let parts: Vec<_> = p.iter().collect();
        let tail = &parts[parts.len().saturating_sub(2)..];
        tail.iter()
            .map(|c| c.to_string_lossy())
            .collect::<Vec<_>>()
            .join("/")
    };
    match (&args.cloud, &args.left, &args.disparity) {
        (Some(ply), _, _) => format!("Parallax terrain map of the cloud {}", name(ply)),
        (None, Some(left), Some(d)) => format!(
            "Parallax terrain map of {} with the given disparity {} (not Parallax's matcher)",
            name(left),
            name(d)
        ),
        (None, Some(left), None) => format!(
            "Parallax terrain map of {}: Parallax {} disparity",
            name(left),
            args.matcher.params(Algorithm::Sgm).algorithm.display_name()
        ),
        (None, None, _) => "Parallax terrain map".to_string(),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(dir) = &args.sequence {
        return super::terrain_sequence::run(&args, dir);
    }
    let params = args.map.params();
    let mut render = args.map.render_options()?;
    render.caption = Some(caption(&args));
    // Before any stereo work: the grid (--cell-m, --extent-m) and map.png must fit.
    let mut mapper = args.map.mapper()?;
    render
        .image_size(mapper.geometry())
        .with_context(|| format!("--px-per-cell {}", args.map.px_per_cell))?;
    let (ground_points, image, stereo_ms, noise) = match (&args.cloud, &args.left) {
        (Some(path), _) => {
            let mut cloud = read_ply_in_frame(path, args.cloud_frame.map(CloudFrameArg::frame))?;
            if cloud.frame == CloudFrame::GroundRep103 {
                cloud = cloud
                    .in_ground_axes(CloudFrame::Ground)
                    .context("REP-103 axes to the ground frame")?;
            }
            let points = match cloud.frame {
                CloudFrame::Ground | CloudFrame::GroundRep103 => {
                    if args.pose.any_given() || args.fit_ground {
                        bail!("{}: the cloud is already in the ground frame; drop --camera-height-m/--tilt-deg/--fit-ground", path.display());
                    }
                    cloud.points
                }
                CloudFrame::CameraOptical => {
                    let pose = camera_pose(&args, &cloud.points).with_context(|| {
                        format!("{}: cloud in the camera optical frame", path.display())
                    })?;
                    let mut pts = cloud.points;
                    pose.apply_in_place(&mut pts);
                    pts
                }
            };
            (points, None, None, None)
        }
        (None, Some(left)) => {
            let cam = pair_cloud(&args, left)?;
            let pose = camera_pose(&args, &cam.points)?;
            let mut pts = cam.points;
            pose.apply_in_place(&mut pts);
            let sigma = match args.disparity {
                Some(_) => args.map.disparity_sigma_px,
                None => Some(args.map.matcher_sigma_px()),
            };
            let noise = sigma
                .map(|disparity_sigma_px| {
                    let model = StereoErrorModel {
                        focal_px: cam.geometry.f_px,
                        baseline_m: cam.geometry.baseline_m,
                        disparity_sigma_px,
                    };
                    StereoHeightNoise::new(&model, &pose).context("--disparity-sigma-px")
                })
                .transpose()?;
            (pts, Some(cam.image), cam.stereo_ms, noise)
        }
        (None, None) => bail!("give --cloud, --left/--right/--calib or --sequence"),
    };
    let patch_cells = 2 * mapper.patch_radius_cells() + 1;
    let start = Instant::now();
    let map = match &noise {
        Some(noise) => mapper.map_with_variance(&ground_points, HeightVariance::Stereo(noise))?,
        None => mapper.map(&ground_points),
    };
    let terrain_ms = start.elapsed().as_secs_f64() * 1e3;
    let files = write_map_files(&args.out, map, &params, patch_cells, &render)?;
    let g = map.geometry();
    let c = map.class_counts();
    let valid = ground_points
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .count();
    outln!(
        "terrain map: {}x{} cells of {} m (x {:.2}..{:.2} m, y {:.2}..{:.2} m), patch {} cells",
        g.cols,
        g.rows,
        g.cell_m,
        g.x_min_m,
        g.x_max_m(),
        g.y_min_m,
        g.y_max_m(),
        patch_cells
    );
    outln!(
        "points:      {} in the map of {valid} valid",
        map.points_binned()
    );
    outln!(
        "cells:       safe {}, somewhat safe {}, unsafe {}, unknown {}",
        c.safe,
        c.somewhat_safe,
        c.r#unsafe,
        c.unknown
    );
    if let Some(ms) = stereo_ms {
        outln!("stereo:      {ms:.2} ms (rectify + disparity + point cloud)");
    }
    outln!("terrain:     {terrain_ms:.2} ms (bin + goodness, one run)");
    if args.all_layers {
        for layer in Layer::ALL {
            let path = args.out.join(format!("layer-{}.pfm", layer.name()));
            write_pfm(&path, &map.layer_image(layer))?;
        }
        outln!("wrote {}/layer-*.pfm", args.out.display());
    }
    if args.overlay {
        let Some(image) = image else {
            bail!("--overlay needs a stereo pair (the PLY cloud has no image)");
        };
        let overlay = with_class_legend(
            &overlay_classes(&image, &ground_points, map)?,
            render.caption.as_deref().unwrap_or_default(),
            params.safe_above,
            params.unsafe_below,
        );
        let path = args.out.join("overlay.png");
        save_rgb_png(&path, &overlay)?;
        outln!("wrote {}", path.display());
    }
    outln!(
        "wrote {} (+ goodness.pfm, elevation.pfm, count.pfm, map.json)",
        files.png.display()
    );
    Ok(())
}
