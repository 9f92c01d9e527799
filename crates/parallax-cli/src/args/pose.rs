//! `--camera-height-m`, `--tilt-deg`: the camera's pose over flat ground, for every command
//! that puts points in the ground frame (`cloud`, `terrain`, `bench stereo`). One type (f64)
//! and one validation (`parallax_geometry::GroundPose::validate`).

use anyhow::bail;
use parallax_geometry::GroundPose;

/// The camera pose flags.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct PoseArgs {
    /// Height of the left camera above flat ground, metres.
    #[arg(long)]
    pub camera_height_m: Option<f64>,
    /// Downward pitch of the camera, degrees (0 = level, positive looks down, 90 straight
    /// down).
    #[arg(long, allow_negative_numbers = true)]
    pub tilt_deg: Option<f64>,
}

impl PoseArgs {
    /// The pose when a height is given (tilt 0 when not), validated; `None` without one. A
    /// tilt alone is an error: it says nothing about where the ground is.
    pub fn pose_if_given(&self) -> anyhow::Result<Option<GroundPose>> {
        match (self.camera_height_m, self.tilt_deg) {
            (None, None) => Ok(None),
            (None, Some(_)) => bail!("--tilt-deg needs --camera-height-m"),
            (Some(h), t) => self.validated(h, t.unwrap_or(0.0)).map(Some),
        }
    }

    /// The pose when both flags are given, validated; `None` unless both are.
    pub fn pose_if_both(&self) -> anyhow::Result<Option<GroundPose>> {
        match (self.camera_height_m, self.tilt_deg) {
            (Some(h), Some(t)) => self.validated(h, t).map(Some),
            _ => Ok(None),
        }
    }

    /// The pose, with `default` standing in for flags not given, validated.
    pub fn pose_or(&self, default: GroundPose) -> anyhow::Result<GroundPose> {
        self.validated(
            self.camera_height_m.unwrap_or(default.camera_height_m),
            self.tilt_deg.unwrap_or(default.tilt_deg),
        )
    }

    /// Whether either flag was given.
    pub fn any_given(&self) -> bool {
        self.camera_height_m.is_some() || self.tilt_deg.is_some()
    }

    fn validated(&self, camera_height_m: f64, tilt_deg: f64) -> anyhow::Result<GroundPose> {
        let pose = GroundPose {
            camera_height_m,
            tilt_deg,
        };
        pose.validate().map_err(|e| {
            let flag = match &e {
                parallax_geometry::GeometryError::Param {
                    name: "tilt_deg", ..
                } => "--tilt-deg",
                _ => "--camera-height-m",
            };
            anyhow::Error::new(e).context(flag)
        })?;
        Ok(pose)
    }
}
