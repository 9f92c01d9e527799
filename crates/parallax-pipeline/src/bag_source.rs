//! Frames from a rosbag2 / MCAP bag: the left and right image topics (`sensor_msgs/Image`
//! or `CompressedImage`) paired by header stamp (exactly, or within a tolerance), each pair
//! calibrated from the latest left and right `CameraInfo`. Input that cannot make a frame
//! (an undecodable message or encoding, an unpaired image, sizes that differ, a CameraInfo
//! that does not fit) is skipped and counted by reason; a corrupt or truncated bag ends the
//! stream with an error after the frames before it.

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

use parallax_geometry::RobotPose;
use parallax_image::GrayImage;
use parallax_ros::bag::{BagMessage, BagMessages, BagReader};
use parallax_ros::cdr::decode;
use parallax_ros::convert::{
    compressed_bytes_to_gray_into, header_stamp, image_bytes_to_gray_into, stereo_calibration,
};
use parallax_ros::msg::{CameraInfo, CompressedImage, Image, RosMessage};
use parallax_stereo::{StereoCalibration, StereoPair};

use crate::bag_poses::{read_poses, OdometryPoses, MAX_POSE_GAP_NS};
use crate::error::PipelineError;
use crate::source::{pair_mismatch, FrameSource, SourceFrame};

/// The four topics a stereo bag is read from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagTopics {
    pub left: String,
    pub right: String,
    pub left_info: String,
    pub right_info: String,
}

impl BagTopics {
    /// `stereo_image_proc`'s names under `namespace`: `NS/left/image_raw`,
    /// `NS/right/image_raw`, `NS/left/camera_info`, `NS/right/camera_info`.
    pub fn in_namespace(namespace: &str) -> Self {
        let ns = namespace.trim_end_matches('/');
        Self {
            left: format!("{ns}/left/image_raw"),
            right: format!("{ns}/right/image_raw"),
            left_info: format!("{ns}/left/camera_info"),
            right_info: format!("{ns}/right/camera_info"),
        }
    }
}

/// How a bag is read.
#[derive(Clone, Debug)]
pub struct BagSourceOptions {
    pub topics: BagTopics,
    /// Left and right stamps this close make a pair (0: equal stamps only), ns.
    pub sync_tolerance_ns: u64,
    /// The images are rectified: only the CameraInfos' P is used.
    pub rectified: bool,
    /// A `nav_msgs/Odometry` topic: each frame takes the pose nearest its stamp (within
    /// [`MAX_POSE_GAP_NS`]), for the fused map.
    pub odom_topic: Option<String>,
}

const UNPAIRED: &str = "unpaired image (no image of the other side within the tolerance)";
/// Images waiting for their other half, per side.
const MAX_PENDING: usize = 8;
/// Pairs waiting for their CameraInfos.
const MAX_WAITING: usize = 4;
/// Frames handed back and kept for reuse, at most.
const MAX_SPARE: usize = 16;

#[derive(Clone, Copy, PartialEq, Eq)]
enum ImageKind {
    Raw,
    Compressed,
}

struct Pending {
    stamp_ns: u64,
    message: BagMessage,
}

/// Bytes of a CameraInfo message before its header's frame id: the CDR encapsulation (4)
/// and the stamp (8). Two messages equal after these describe the same camera.
const CAMERA_INFO_STAMP_END: usize = 12;

pub struct BagSource {
    reader: BagReader,
    messages: BagMessages,
    options: BagSourceOptions,
    kinds: [ImageKind; 2],
    pending: [VecDeque<Pending>; 2],
    waiting: VecDeque<(Pending, Pending)>,
    info: [Option<CameraInfo>; 2],
    calibration: Option<(CameraInfo, CameraInfo, StereoCalibration)>,
    skipped: BTreeMap<String, usize>,
    first_stamp_ns: Option<u64>,
    frames: usize,
    ended: bool,
    /// The odometry's poses (read before the frames).
    poses: Option<OdometryPoses>,
    /// Message buffers done with, reused for the next messages.
    free: Vec<BagMessage>,
    /// Frames handed back by the loop ([`FrameSource::recycle`]), refilled in place.
    spare: Vec<SourceFrame>,
    /// The last CameraInfo message of each side, as read: one equal to it past the stamp
    /// is not decoded again.
    info_bytes: [Vec<u8>; 2],
}

impl BagSource {
    /// Opens `path` and checks that it has the four topics with image and CameraInfo
    /// types (an error lists the topics it has).
    pub fn open(path: &Path, options: BagSourceOptions) -> Result<Self, PipelineError> {
        let reader = BagReader::open(path).map_err(|source| PipelineError::Ros { source })?;
        let bad = |problem: String| PipelineError::Bag {
            path: path.to_path_buf(),
            problem,
        };
        let t = &options.topics;
        let mut kinds = [ImageKind::Raw; 2];
        for (i, topic) in [&t.left, &t.right].into_iter().enumerate() {
            let info = reader.topic(topic).ok_or_else(|| {
                bad(format!(
                    "no topic {topic}; the bag has: {}",
                    reader.topic_list()
                ))
            })?;
            kinds[i] = match info.type_name.as_str() {
                Image::TYPE_NAME => ImageKind::Raw,
                CompressedImage::TYPE_NAME => ImageKind::Compressed,
                other => {
                    return Err(bad(format!(
                        "topic {topic} carries {other}, not {} or {}",
                        Image::TYPE_NAME,
                        CompressedImage::TYPE_NAME
                    )))
                }
            };
        }
        for topic in [&t.left_info, &t.right_info] {
            let info = reader.topic(topic).ok_or_else(|| {
                bad(format!(
                    "no topic {topic} (the calibration); the bag has: {}",
                    reader.topic_list()
                ))
            })?;
            if info.type_name != CameraInfo::TYPE_NAME {
                return Err(bad(format!(
                    "topic {topic} carries {}, not {}",
                    info.type_name,
                    CameraInfo::TYPE_NAME
                )));
            }
        }
        let poses = match &options.odom_topic {
            None => None,
            Some(topic) => Some(read_poses(&reader, topic, &bad)?),
        };
        let messages = reader.messages();
        Ok(Self {
            reader,
            messages,
            options,
            kinds,
            pending: [VecDeque::new(), VecDeque::new()],
            waiting: VecDeque::new(),
            info: [None, None],
            calibration: None,
            skipped: BTreeMap::new(),
            first_stamp_ns: None,
            frames: 0,
            ended: false,
            poses,
            free: Vec::new(),
            spare: Vec::new(),
            info_bytes: [Vec::new(), Vec::new()],
        })
    }

    fn skip(&mut self, reason: String) {
        *self.skipped.entry(reason).or_insert(0) += 1;
    }

    /// Which side (0 left, 1 right) an image topic is, or `None`.
    fn side_of(&self, topic: &str) -> Option<usize> {
        let t = &self.options.topics;
        if topic == t.left {
            Some(0)
        } else if topic == t.right {
            Some(1)
        } else {
            None
        }
    }

    /// Takes in one message; returns a pair ready for its frame, if it made one.
    fn take(&mut self, message: BagMessage) -> Option<(Pending, Pending)> {
        let topics = &self.options.topics;
        let info_side = if *message.topic == *topics.left_info {
            Some(0)
        } else if *message.topic == *topics.right_info {
            Some(1)
        } else {
            None
        };
        if let Some(side) = info_side {
            let unchanged = self.info[side].is_some()
                && message.data.len() > CAMERA_INFO_STAMP_END
                && self.info_bytes[side].get(CAMERA_INFO_STAMP_END..)
                    == message.data.get(CAMERA_INFO_STAMP_END..);
            if !unchanged {
                match decode::<CameraInfo>(&message.data, &message.topic) {
                    Ok(info) => {
                        self.info[side] = Some(info);
                        self.info_bytes[side].clear();
                        self.info_bytes[side].extend_from_slice(&message.data);
                    }
                    Err(e) => self.skip(format!("undecodable CameraInfo: {e}")),
                }
            }
            self.free.push(message);
            return self.waiting_ready();
        }
        let Some(side) = self.side_of(&message.topic) else {
            self.free.push(message);
            return None;
        };
        let stamp_ns = match header_stamp(&message.data, &message.topic) {
            Ok(s) => s.as_nanos(),
            Err(e) => {
                self.skip(format!("undecodable image message: {e}"));
                self.free.push(message);
                return None;
            }
        };
        let other = 1 - side;
        let tolerance = self.options.sync_tolerance_ns;
        let best = self.pending[other]
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.stamp_ns.abs_diff(stamp_ns)))
            .filter(|&(_, d)| d <= tolerance)
            .min_by_key(|&(_, d)| d)
            .map(|(i, _)| i);
        let Some(i) = best else {
            if self.pending[side].len() == MAX_PENDING {
                if let Some(old) = self.pending[side].pop_front() {
                    self.free.push(old.message);
                }
                self.skip(UNPAIRED.into());
            }
            self.pending[side].push_back(Pending { stamp_ns, message });
            return None;
        };
        // the match and everything older on the other side leave; the older ones never pair
        // the match and everything older on the other side leave; the older ones never pair
        for _ in 0..i {
            if let Some(old) = self.pending[other].pop_front() {
                self.free.push(old.message);
                self.skip(UNPAIRED.into());
            }
        }
        let matched = self.pending[other].pop_front()?;
        let this = Pending { stamp_ns, message };
        let pair = if side == 0 {
            (this, matched)
        } else {
            (matched, this)
        };
        self.waiting.push_back(pair);
        if self.waiting.len() > MAX_WAITING {
            if let Some((l, r)) = self.waiting.pop_front() {
                self.free.push(l.message);
                self.free.push(r.message);
            }
            self.skip("pair without CameraInfo on both sides".into());
        }
        self.waiting_ready()
    }

    /// The oldest waiting pair once both CameraInfos are known.
    fn waiting_ready(&mut self) -> Option<(Pending, Pending)> {
        if self.info[0].is_some() && self.info[1].is_some() {
            self.waiting.pop_front()
        } else {
            None
        }
    }

    /// Decodes an image message into `out` (its pixels reused).
    fn image(&self, side: usize, m: &BagMessage, out: &mut GrayImage) -> Result<(), String> {
        let result = match self.kinds[side] {
            ImageKind::Raw => image_bytes_to_gray_into(&m.data, &m.topic, out),
            ImageKind::Compressed => compressed_bytes_to_gray_into(&m.data, &m.topic, out),
        };
        result.map(|_| ()).map_err(|e| e.to_string())
    }

    /// The calibration of the current CameraInfos (rebuilt only when they change).
    fn current_calibration(&mut self) -> Result<&StereoCalibration, String> {
        let (Some(l), Some(r)) = (&self.info[0], &self.info[1]) else {
            return Err("pair without CameraInfo on both sides".into());
        };
        let same = self
            .calibration
            .as_ref()
            .is_some_and(|(cl, cr, _)| cl.same_camera(l) && cr.same_camera(r));
        if !same {
            let t = &self.options.topics;
            let calib = stereo_calibration(
                l,
                r,
                [t.left_info.as_str(), t.right_info.as_str()],
                self.options.rectified,
            )
            .map_err(|e| format!("CameraInfo: {e}"))?;
            self.calibration = Some((l.clone(), r.clone(), calib));
        }
        self.calibration
            .as_ref()
            .map(|(_, _, c)| c)
            .ok_or_else(|| "pair without CameraInfo on both sides".into())
    }

    /// The frame of a ready pair, or the reason it is skipped; the pair's messages go
    /// back to the free buffers either way.
    fn frame(&mut self, left: Pending, right: Pending) -> Result<SourceFrame, String> {
        let mut frame = self.spare.pop().unwrap_or_else(empty_frame);
        let result = self.fill(&left, &right, &mut frame);
        self.free.push(left.message);
        self.free.push(right.message);
        match result {
            Ok(()) => Ok(frame),
            Err(reason) => {
                self.spare.push(frame);
                Err(reason)
            }
        }
    }

    /// Fills `frame` (a new one, or one handed back: its images, names and calibration
    /// are reused) with a ready pair.
    fn fill(
        &mut self,
        left: &Pending,
        right: &Pending,
        frame: &mut SourceFrame,
    ) -> Result<(), String> {
        self.image(0, &left.message, &mut frame.pair.left)?;
        self.image(1, &right.message, &mut frame.pair.right)?;
        let (left_image, right_image) = (&frame.pair.left, &frame.pair.right);
        // the sizes first: a mismatch is the reason, whatever the CameraInfo says
        if let Some(reason) = pair_mismatch(left_image, right_image, None) {
            return Err(reason);
        }
        let calibration = self.current_calibration()?;
        if let Some(reason) = pair_mismatch(left_image, right_image, Some(calibration)) {
            return Err(reason);
        }
        if frame.pair.calibration.as_ref() != Some(calibration) {
            frame.pair.calibration = Some(calibration.clone());
        }
        let pose = self.poses.as_ref().and_then(|p| p.nearest(left.stamp_ns));
        if self.poses.is_some() && pose.is_none() {
            return Err(format!(
                "no odometry within {} ms of the pair's stamp",
                MAX_POSE_GAP_NS / 1_000_000
            ));
        }
        let first = *self.first_stamp_ns.get_or_insert(left.stamp_ns);
        use std::fmt::Write as _;
        frame.name.clear();
        let _ = write!(frame.name, "frame_{:06}", self.frames);
        frame.pair.name.clear();
        frame.pair.name.push_str(&frame.name);
        self.frames += 1;
        frame.frame_id.clear();
        if let Some(info) = &self.info[0] {
            frame.frame_id.push_str(&info.header.frame_id);
        }
        frame.pair.left_path = None;
        frame.pair.right_path = None;
        frame.stamp_s = left.stamp_ns.saturating_sub(first) as f64 * 1e-9;
        frame.stamp_ns = left.stamp_ns;
        frame.pose = pose;
        Ok(())
    }

    /// The next message, in a free buffer when there is one.
    fn next_message(&mut self) -> Option<Result<BagMessage, parallax_ros::RosError>> {
        let mut m = self.free.pop().unwrap_or_default();
        match self.messages.next_into(&mut m) {
            None => {
                self.free.push(m);
                None
            }
            Some(Ok(())) => Some(Ok(m)),
            Some(Err(e)) => Some(Err(e)),
        }
    }
}

/// A frame with nothing in it yet.
fn empty_frame() -> SourceFrame {
    SourceFrame {
        name: String::new(),
        pair: StereoPair {
            name: String::new(),
            left: GrayImage::new(0, 0, 0),
            right: GrayImage::new(0, 0, 0),
            calibration: None,
            left_path: None,
            right_path: None,
        },
        stamp_s: 0.0,
        stamp_ns: 0,
        frame_id: String::new(),
        pose: None,
    }
}

impl FrameSource for BagSource {
    fn next_frame(&mut self) -> Option<Result<SourceFrame, PipelineError>> {
        loop {
            if let Some((left, right)) = self.waiting_ready() {
                match self.frame(left, right) {
                    Ok(frame) => return Some(Ok(frame)),
                    Err(reason) => {
                        self.skip(reason);
                        continue;
                    }
                }
            }
            if self.ended {
                return None;
            }
            let ready = match self.next_message() {
                None => {
                    self.ended = true;
                    let unpaired = self.pending[0].len() + self.pending[1].len();
                    for _ in 0..unpaired {
                        self.skip(UNPAIRED.into());
                    }
                    if self.info[0].is_some() && self.info[1].is_some() {
                        continue; // the waiting pairs make their frames first
                    }
                    for _ in 0..self.waiting.len() {
                        self.skip("pair without CameraInfo on both sides".into());
                    }
                    return None;
                }
                Some(Err(source)) => {
                    self.ended = true;
                    return Some(Err(PipelineError::Ros { source }));
                }
                Some(Ok(m)) => self.take(m),
            };
            if let Some((left, right)) = ready {
                match self.frame(left, right) {
                    Ok(frame) => return Some(Ok(frame)),
                    Err(reason) => self.skip(reason),
                }
            }
        }
    }

    fn len_hint(&self) -> usize {
        let count = |topic: &str| {
            self.reader
                .topic(topic)
                .and_then(|t| t.message_count)
                .unwrap_or(0)
        };
        let t = &self.options.topics;
        count(&t.left).min(count(&t.right)) as usize
    }

    fn skipped(&self) -> BTreeMap<String, usize> {
        self.skipped.clone()
    }

    fn recycle(&mut self, frame: SourceFrame) {
        // as many as can be in flight come back; more are not kept
        if self.spare.len() < MAX_SPARE {
            self.spare.push(frame);
        }
    }

    fn describe(&self) -> String {
        self.reader.path.display().to_string()
    }

    fn drive_poses(&self) -> Option<&[RobotPose]> {
        self.poses.as_ref().map(OdometryPoses::poses)
    }
}
