//! `--left`, `--right`, `--calib`: the image pair of `rectify`, `disparity` and `cloud`
//! (and, optional, of `terrain` and `bench stereo`).

use std::path::PathBuf;

use anyhow::Context;
use parallax_stereo::{
    load_calibration_with_cameras, source::load_pair, StereoCalibration, StereoPair,
};

const LEFT_HELP: &str = "Left image";
const RIGHT_HELP: &str = "Right image";
const CALIB_HELP: &str = "Calibration: one stereo file, or LEFT.yaml,RIGHT.yaml (ROS \
                          camera_info); without it the pair is taken as rectified";
/// The `--calib` help of the commands that require it (`#[command(mut_arg(..))]`).
pub const REQUIRED_CALIB_HELP: &str =
    "Calibration: one stereo file, or LEFT.yaml,RIGHT.yaml (ROS camera_info)";

const CAMERAS_HELP: &str = "Cameras of a KITTI calibration file (P0..P3 or \
                            calib_cam_to_cam.txt), LEFT,RIGHT: 0,1 grey (the default) or 2,3 \
                            colour. Images of the file's rectified size (S_rect) are taken as \
                            already rectified";

/// `--cameras L,R`: two camera numbers.
pub fn parse_cameras(text: &str) -> Result<(u8, u8), String> {
    let bad = || format!("expected LEFT,RIGHT camera numbers such as 2,3, got '{text}'");
    let (l, r) = text.split_once(',').ok_or_else(bad)?;
    let l: u8 = l.trim().parse().map_err(|_| bad())?;
    let r: u8 = r.trim().parse().map_err(|_| bad())?;
    if l > 3 || r > 3 || l == r {
        return Err(format!(
            "KITTI has cameras 0-3 (0/1 grey, 2/3 colour); give two different ones, got '{text}'"
        ));
    }
    Ok((l, r))
}

/// A stereo pair given as two image files and its calibration.
#[derive(clap::Args, Clone, Debug)]
pub struct PairArgs {
    #[arg(long, help = LEFT_HELP)]
    pub left: PathBuf,
    #[arg(long, help = RIGHT_HELP)]
    pub right: PathBuf,
    #[arg(long, value_delimiter = ',', help = CALIB_HELP)]
    pub calib: Vec<PathBuf>,
    #[arg(long, value_parser = parse_cameras, requires = "calib", help = CAMERAS_HELP)]
    pub cameras: Option<(u8, u8)>,
}

/// The same flags for a command that can also run without a pair (a built-in scene):
/// `--left` and `--right` go together, `--calib` needs them.
#[derive(clap::Args, Clone, Debug)]
pub struct OptionalPairArgs {
    #[arg(long, requires = "right", help = LEFT_HELP)]
    pub left: Option<PathBuf>,
    #[arg(long, requires = "left", help = RIGHT_HELP)]
    pub right: Option<PathBuf>,
    #[arg(long, value_delimiter = ',', requires = "left", help = CALIB_HELP)]
    pub calib: Vec<PathBuf>,
    #[arg(long, value_parser = parse_cameras, requires = "calib", help = CAMERAS_HELP)]
    pub cameras: Option<(u8, u8)>,
}

impl OptionalPairArgs {
    /// The pair's files, when given.
    pub fn files(&self) -> Option<PairArgs> {
        match (&self.left, &self.right) {
            (Some(left), Some(right)) => Some(PairArgs {
                left: left.clone(),
                right: right.clone(),
                calib: self.calib.clone(),
                cameras: self.cameras,
            }),
            _ => None,
        }
    }
}

impl PairArgs {
    /// The calibration, if `--calib` was given.
    pub fn calibration(&self) -> anyhow::Result<Option<StereoCalibration>> {
        load_optional_calibration(&self.calib, self.cameras)
    }

    /// The calibration a command cannot do without (`what` says what needs it).
    pub fn required_calibration(&self, what: &str) -> anyhow::Result<StereoCalibration> {
        self.calibration()?
            .with_context(|| format!("--calib is required: {what}"))
    }

    /// Loads the pair (decimated by `decimate`), with `calibration` attached.
    pub fn load(
        &self,
        calibration: Option<&StereoCalibration>,
        decimate: usize,
    ) -> anyhow::Result<StereoPair> {
        Ok(load_pair(&self.left, &self.right, calibration, decimate)?)
    }
}

/// The calibration of `--calib` files (none when the list is empty), with the
/// `--cameras` choice of a KITTI file.
pub fn load_optional_calibration(
    calib: &[PathBuf],
    cameras: Option<(u8, u8)>,
) -> anyhow::Result<Option<StereoCalibration>> {
    if calib.is_empty() {
        return Ok(None);
    }
    Ok(Some(
        load_calibration_with_cameras(calib, cameras).context("cannot load calibration")?,
    ))
}
