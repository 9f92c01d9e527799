//! A drive as frame folders: each sub-folder of DIR holding the Middlebury layout
//! (`im0.png`, `im1.png`, `calib.txt`), sorted by name, as `parallax render --frames` writes;
//! poses in DIR/poses.txt (TUM) or a given file, one per frame.

use std::path::{Path, PathBuf};

use parallax_geometry::{read_tum_poses_for_frames, RobotPose};
use parallax_stereo::source::load_pair;
use parallax_stereo::{load_calibration, StereoPair};

use crate::error::PipelineError;

/// The files of one frame folder.
pub const FRAME_LEFT: &str = "im0.png";
pub const FRAME_RIGHT: &str = "im1.png";
pub const FRAME_CALIB: &str = "calib.txt";
/// The rate of frames with neither a given rate nor pose stamps.
pub const DEFAULT_FPS: f64 = 10.0;
/// The default pose file inside the sequence folder.
pub const SEQUENCE_POSES: &str = "poses.txt";

/// The frames of a drive and their poses.
pub struct Sequence {
    pub dir: PathBuf,
    pub frames: Vec<PathBuf>,
    /// One per frame, when a pose file was given or `DIR/poses.txt` exists.
    pub poses: Option<Vec<RobotPose>>,
    /// Each pair is decimated by this (1: full size; `--decimate`).
    pub decimation: usize,
}

/// One loaded frame.
pub struct SequenceFrame {
    pub index: usize,
    pub name: String,
    pub pair: StereoPair,
    pub pose: Option<RobotPose>,
    /// Seconds from the first frame: `index / fps` when a rate is given, else the pose
    /// stamps, else 10 frames a second.
    pub stamp_s: f64,
}

impl Sequence {
    /// The frame folders of `dir` (sorted by name) and their poses: `poses` if given (then
    /// required), else `DIR/poses.txt` when it exists.
    pub fn open(dir: &Path, poses: Option<&Path>) -> Result<Self, PipelineError> {
        Self {
            dir: dir.to_path_buf(),
            frames: Self::frame_dirs(dir)?,
            poses: None,
            decimation: 1,
        }
        .with_poses(poses)
    }

    fn with_poses(mut self, poses: Option<&Path>) -> Result<Self, PipelineError> {
        let default = self.dir.join(SEQUENCE_POSES);
        let path = match poses {
            Some(p) => Some(p.to_path_buf()),
            None => default.is_file().then_some(default),
        };
        if let Some(path) = path {
            self.poses = Some(read_tum_poses_for_frames(&path, self.frames.len())?);
        }
        Ok(self)
    }

    /// The sub-folders of `dir` holding `im0.png`, sorted by name.
    pub fn frame_dirs(dir: &Path) -> Result<Vec<PathBuf>, PipelineError> {
        let io = |source| PipelineError::Io {
            path: dir.to_path_buf(),
            source,
        };
        let mut frames = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            if path.is_dir() && path.join(FRAME_LEFT).is_file() {
                frames.push(path);
            }
        }
        frames.sort();
        if frames.is_empty() {
            return Err(PipelineError::Sequence {
                path: dir.to_path_buf(),
                problem: format!(
                    "no frame folders (expected sub-folders with {FRAME_LEFT}, {FRAME_RIGHT} and {FRAME_CALIB}, as `parallax render --frames` writes)"
                ),
            });
        }
        Ok(frames)
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Loads frame `index` (`fps`, when given, stamps the frames instead of the poses).
    pub fn load(&self, index: usize, fps: Option<f64>) -> Result<SequenceFrame, PipelineError> {
        let dir = &self.frames[index];
        let name = dir
            .file_name()
            .map_or_else(|| index.to_string(), |n| n.to_string_lossy().into_owned());
        let stereo = |source| PipelineError::Stereo {
            frame: name.clone(),
            source,
        };
        let calib = load_calibration(&[dir.join(FRAME_CALIB)]).map_err(|e| stereo(e.into()))?;
        let pair = load_pair(
            &dir.join(FRAME_LEFT),
            &dir.join(FRAME_RIGHT),
            Some(&calib),
            self.decimation,
        )
        .map_err(stereo)?;
        let pose = self.poses.as_ref().map(|p| p[index]);
        let stamp_s = match (fps, &pose, self.poses.as_ref().and_then(|p| p.first())) {
            (Some(fps), _, _) => index as f64 / fps.max(1e-9),
            (None, Some(p), Some(first)) => p.time_s() - first.time_s(),
            _ => index as f64 / DEFAULT_FPS,
        };
        Ok(SequenceFrame {
            index,
            name,
            pair,
            pose,
            stamp_s,
        })
    }
}
