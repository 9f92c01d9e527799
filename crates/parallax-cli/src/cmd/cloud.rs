//! `parallax cloud`: rectify, match and reproject a calibrated pair into a PLY cloud, in
//! the left camera optical frame or, given the camera height (and tilt), the ground frame.

use parallax_matcher::Algorithm;
use std::path::PathBuf;

use anyhow::Context;
use parallax_stereo::cloud::CloudFrame;
use parallax_stereo::{write_ply, write_ply_organized, EngineConfig, PlyFormat, StereoEngine};

use crate::args::matcher::MatcherArgs;
use crate::args::pair::PairArgs;
use crate::args::pose::PoseArgs;
use crate::args::preprocess::PreprocessArgs;

/// Arguments of `parallax cloud`.
///
/// With --camera-height-m (and --tilt-deg, default 0) the cloud is written in the ground
/// frame (x right, y forward, z up, origin on the ground below the camera); without them in
/// the left camera's optical frame.
#[derive(clap::Args)]
#[command(mut_arg("calib", |a| a.required(true).help(crate::args::pair::REQUIRED_CALIB_HELP)))]
#[command(mut_arg("tilt_deg", |a| a.requires("camera_height_m")))]
#[command(mut_arg("camera_height_m", |a| a.help(
    "Height of the left camera above flat ground, metres: the cloud is then written in the \
     ground frame (x right, y forward, z up, origin on the ground below the camera)"
)))]
pub struct Args {
    // The pair and its calibration (--calib required).
    #[command(flatten)]
    pub pair: PairArgs,
    // With --camera-height-m (and --tilt-deg, default 0) the cloud is written in the
    // ground frame (x right, y forward, z up, origin on the ground below the camera).
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Write ASCII PLY instead of binary little-endian.
    #[arg(long)]
    pub ascii: bool,
    /// Leave out the intensity property.
    #[arg(long)]
    pub no_intensity: bool,
    /// Write the ground-frame cloud in ROS REP-103 axes (x forward, y left, z up; same
    /// origin) instead of the paper's (x right, y forward, z up). Needs --camera-height-m.
    #[arg(long, requires = "camera_height_m")]
    pub rep103: bool,
    /// Write an organised cloud: one point per pixel of the left image, row-major, NaN where
    /// there is none, with a `comment organized W H` line (as ROS organised PointCloud2).
    #[arg(long)]
    pub organized: bool,
    /// Leave out points farther than this (depth, metres; `inf` keeps every point). Default:
    /// the depth of 2 px of disparity, below which the sub-pixel noise is over 10 % of the depth.
    #[arg(long)]
    pub max_range_m: Option<f64>,
    #[command(flatten)]
    pub preprocess: PreprocessArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    /// Output PLY file.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // the output's folder is made (or refused) before any work
    crate::out::prepare_output_file("--out", &args.out)?;
    let ground = args.pose.pose_if_given()?;
    let calib = args
        .pair
        .required_calibration("a point cloud needs the rig's geometry")?;
    let pair = args.pair.load(Some(&calib), args.preprocess.decimate)?;
    let config = EngineConfig {
        matcher: args.matcher.params(Algorithm::Sgm),
        alpha: args.preprocess.alpha(),
        cloud: true,
        ground,
        cloud_intensity: !args.no_intensity,
        max_range_m: args.max_range_m,
    };
    let mut engine = StereoEngine::new(config)?;
    let frame = engine.process(&pair)?;
    crate::diagnose::warn_if_calibration_misfits(&pair);
    crate::diagnose::warn_if_sparse(&mut engine, &pair, &frame.disparity);
    let mut cloud = frame
        .cloud
        .context("no point cloud was produced (the calibration has no rectified geometry)")?;
    if args.rep103 {
        cloud = cloud
            .in_ground_axes(CloudFrame::GroundRep103)
            .context("--rep103 needs the ground frame (--camera-height-m)")?;
    }
    let format = if args.ascii {
        PlyFormat::Ascii
    } else {
        PlyFormat::BinaryLittleEndian
    };
    let n = if args.organized {
        write_ply_organized(&args.out, &cloud, format)?
    } else {
        write_ply(&args.out, &cloud, format)?
    };
    outln!(
        "{n} points ({} frame) -> {}",
        cloud.frame.name(),
        args.out.display()
    );
    Ok(())
}
