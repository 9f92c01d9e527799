//! Where the loop's frames come from: [`FrameSource`] yields stereo pairs with their stamp
//! and optical frame, one at a time, on the reader thread; [`SequenceSource`] (frame
//! folders) and [`crate::BagSource`] (a rosbag2 / MCAP bag, paired by stamp) are the two.

use std::collections::BTreeMap;

use parallax_geometry::RobotPose;
use parallax_stereo::StereoPair;
use parallax_terrain::{GridGeometry, TerrainError, TerrainParams};

use crate::error::PipelineError;
use crate::sequence::Sequence;

/// One frame from a source.
pub struct SourceFrame {
    pub name: String,
    pub pair: StereoPair,
    /// Seconds from the first frame (paces `--realtime`).
    pub stamp_s: f64,
    /// The left image's stamp, nanoseconds since the epoch (bags; a sequence counts from 0).
    pub stamp_ns: u64,
    /// The left camera's optical frame (the CameraInfo's frame_id; empty when not known).
    pub frame_id: String,
    /// The robot's pose at the frame (poses file, or the odometry nearest its stamp).
    pub pose: Option<RobotPose>,
}

/// Why a stream's left/right images and calibration cannot make a frame: left and right of
/// different sizes, or (when given) a calibration from CameraInfo for another image size.
/// The reason is the text of a counted skip.
pub fn pair_mismatch(
    left: &parallax_image::GrayImage,
    right: &parallax_image::GrayImage,
    calibration: Option<&parallax_stereo::StereoCalibration>,
) -> Option<String> {
    if !left.same_size(right) {
        return Some(format!(
            "left and right of different sizes ({}x{} and {}x{})",
            left.width(),
            left.height(),
            right.width(),
            right.height()
        ));
    }
    match calibration.and_then(|c| c.image_size) {
        Some(s) if s.width != left.width() || s.height != left.height() => Some(format!(
            "CameraInfo for {}x{} images, the images are {}x{}",
            s.width,
            s.height,
            left.width(),
            left.height()
        )),
        _ => None,
    }
}

/// A stream of frames, read on the loop's reader thread.
pub trait FrameSource: Send {
    /// The next frame, an error that ends the stream, or `None` at the end.
    fn next_frame(&mut self) -> Option<Result<SourceFrame, PipelineError>>;
    /// How many frames to expect (for progress; a bag's estimate).
    fn len_hint(&self) -> usize;
    /// Input left out so far, by reason (counted skips: undecodable, unpaired, mismatched).
    fn skipped(&self) -> BTreeMap<String, usize> {
        BTreeMap::new()
    }
    /// Frames the source itself left out for a newer one (a live source whose engine fell
    /// behind: the latest pair wins); added to the report's `dropped`.
    fn dropped(&self) -> usize {
        0
    }
    /// The time the last frame took to decode, ms, when the source measures it itself (a
    /// live source, whose `next_frame` also waits for the messages to come); `None`: the
    /// whole `next_frame` call is the decode time.
    fn last_decode_ms(&self) -> Option<f64> {
        None
    }
    /// A frame the loop is done with, handed back so that the source can fill its
    /// buffers (images, names) again instead of allocating new ones; by default dropped.
    fn recycle(&mut self, frame: SourceFrame) {
        drop(frame);
    }
    /// Where the frames come from, for messages.
    fn describe(&self) -> String;
    /// Every pose of the drive, known before the frames (they size the fused map's grid);
    /// `None` without poses.
    fn drive_poses(&self) -> Option<&[RobotPose]> {
        None
    }
    /// The fused map's grid in the first pose's ground frame, or `None` when the source
    /// has no poses. By default the drive's grid over [`drive_poses`](Self::drive_poses);
    /// a live source, whose poses come with its frames, gives a fixed extent instead.
    fn fused_grid(&self, params: &TerrainParams) -> Option<Result<GridGeometry, TerrainError>> {
        match self.drive_poses() {
            Some(poses) if !poses.is_empty() => Some(crate::drive::drive_grid(params, poses)),
            _ => None,
        }
    }
}

/// A [`Sequence`]'s frames in order.
pub struct SequenceSource<'a> {
    sequence: &'a Sequence,
    fps: Option<f64>,
    next: usize,
}

impl<'a> SequenceSource<'a> {
    /// `fps`, when given, stamps the frames instead of the poses.
    pub fn new(sequence: &'a Sequence, fps: Option<f64>) -> Self {
        Self {
            sequence,
            fps,
            next: 0,
        }
    }
}

impl FrameSource for SequenceSource<'_> {
    fn next_frame(&mut self) -> Option<Result<SourceFrame, PipelineError>> {
        if self.next >= self.sequence.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.sequence.load(i, self.fps).map(|f| SourceFrame {
            name: f.name,
            pair: f.pair,
            stamp_s: f.stamp_s,
            stamp_ns: (f.stamp_s.max(0.0) * 1e9).round() as u64,
            frame_id: String::new(),
            pose: f.pose,
        }))
    }

    fn len_hint(&self) -> usize {
        self.sequence.len()
    }

    fn describe(&self) -> String {
        self.sequence.dir.display().to_string()
    }

    fn drive_poses(&self) -> Option<&[RobotPose]> {
        self.sequence.poses.as_deref()
    }
}
