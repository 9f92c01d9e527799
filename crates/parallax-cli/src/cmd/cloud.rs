//! `parallax cloud`: rectify, match and reproject a calibrated pair into a PLY cloud, in
//! the left camera optical frame or, given the camera height (and tilt), the ground frame.

use std::path::PathBuf;

use anyhow::Context;
use parallax_stereo::{
    load_calibration, source::load_pair, write_ply, EngineConfig, GroundPose, PlyFormat,
    StereoEngine,
};

use super::matcher_args::MatcherArgs;
use super::preprocess_args::PreprocessArgs;

/// Arguments of `parallax cloud`.
#[derive(clap::Args)]
pub struct Args {
    /// Left image.
    #[arg(long)]
    pub left: PathBuf,
    /// Right image.
    #[arg(long)]
    pub right: PathBuf,
    /// Calibration (one file, or LEFT.yaml,RIGHT.yaml).
    #[arg(long, value_delimiter = ',', required = true)]
    pub calib: Vec<PathBuf>,
    /// Height of the left camera above flat ground, metres: the cloud is then written in
    /// the ground frame (x right, y forward, z up, origin on the ground below the camera).
    #[arg(long)]
    pub camera_height_m: Option<f64>,
    /// Downward pitch of the camera, degrees (with --camera-height-m).
    #[arg(long, requires = "camera_height_m", allow_negative_numbers = true)]
    pub tilt_deg: Option<f64>,
    /// Write ASCII PLY instead of binary little-endian.
    #[arg(long)]
    pub ascii: bool,
    /// Leave out the intensity property.
    #[arg(long)]
    pub no_intensity: bool,
    #[command(flatten)]
    pub preprocess: PreprocessArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    /// Output PLY file.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let calib = load_calibration(&args.calib).context("cannot load calibration")?;
    let pair = load_pair(
        &args.left,
        &args.right,
        Some(&calib),
        args.preprocess.decimate,
    )?;
    let ground = args.camera_height_m.map(|h| GroundPose {
        camera_height_m: h,
        tilt_deg: args.tilt_deg.unwrap_or(0.0),
    });
    let config = EngineConfig {
        matcher: args.matcher.params(),
        alpha: args.preprocess.alpha,
        cloud: true,
        ground,
        cloud_intensity: !args.no_intensity,
    };
    let mut engine = StereoEngine::new(config)?;
    let frame = engine.process(&pair)?;
    let cloud = frame
        .cloud
        .context("no point cloud was produced (the calibration has no rectified geometry)")?;
    let format = if args.ascii {
        PlyFormat::Ascii
    } else {
        PlyFormat::BinaryLittleEndian
    };
    let n = write_ply(&args.out, &cloud, format)?;
    outln!(
        "{n} points ({} frame) -> {}",
        cloud.frame.name(),
        args.out.display()
    );
    Ok(())
}
