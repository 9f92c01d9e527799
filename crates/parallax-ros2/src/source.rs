//! Frames from live ROS 2 topics: the left and right images (`sensor_msgs/Image`, or
//! `CompressedImage` with `--compressed`) paired by header stamp, calibrated from the
//! latest left and right `CameraInfo`, each with the odometry pose nearest its stamp when
//! an odometry topic is given. When the engine falls behind, the latest pair wins: older
//! complete pairs waiting at the source are dropped (counted). Input that cannot make a
//! frame is counted by cause and warned about once per cause; the node keeps running.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use parallax_geometry::RobotPose;
use parallax_image::GrayImage;
use parallax_pipeline::{
    live_grid, nearest_pose, pair_mismatch, BagTopics, FrameSource, PipelineError, SourceFrame,
    MAX_POSE_GAP_NS,
};
use parallax_ros::convert::{compressed_to_gray, image_to_gray, odometry_pose, stereo_calibration};
use parallax_ros::msg::{CameraInfo, CompressedImage, Header, Image, Odometry};
use parallax_stereo::{StereoCalibration, StereoPair};
use parallax_terrain::{GridGeometry, TerrainError, TerrainParams};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::ros2::ReadError;
use ros2_client::Subscription;

/// Called with a warning's text, once per cause.
pub type Warn = Arc<dyn Fn(&str) + Send + Sync>;

/// What the source subscribes to and how it pairs.
#[derive(Clone, Debug)]
pub struct Ros2SourceOptions {
    pub topics: BagTopics,
    /// The image topics carry `sensor_msgs/CompressedImage` (png / jpeg).
    pub compressed: bool,
    /// The images are rectified: only the CameraInfos' P is used.
    pub rectified: bool,
    /// Left and right stamps this close make a pair (0: equal stamps only), ns.
    pub sync_tolerance_ns: u64,
    /// A `nav_msgs/Odometry` topic: each frame takes the pose nearest its stamp (within
    /// [`MAX_POSE_GAP_NS`]), and the fused map is made.
    pub odom_topic: Option<String>,
    /// How far the fused map reaches from the first pose, m (its poses are not known
    /// ahead, so its grid is the frame's extent grown by this every way).
    pub map_radius_m: f64,
    /// Stop after this many frames (`None`: until stopped).
    pub max_frames: Option<usize>,
}

const UNPAIRED: &str = "unpaired image (no image of the other side within the tolerance)";
const NO_INFO: &str = "pair without CameraInfo on both sides";
/// Images waiting for their other half, per side.
const MAX_PENDING: usize = 8;
/// Pairs waiting for their CameraInfos.
const MAX_WAITING: usize = 4;
/// Odometry poses kept for the frames to come.
const MAX_POSES: usize = 4096;
/// How often the stop flag is looked at while no message comes.
const STOP_POLL: Duration = Duration::from_millis(50);

/// One side's image subscription.
pub(crate) enum ImageSubscription {
    Raw(Subscription<Image>),
    Compressed(Subscription<CompressedImage>),
}

/// A received image message.
enum Received {
    Raw(Image),
    Compressed(CompressedImage),
}

impl Received {
    fn header(&self) -> &Header {
        match self {
            Received::Raw(m) => &m.header,
            Received::Compressed(m) => &m.header,
        }
    }

    fn gray(&self, what: &str) -> Result<GrayImage, String> {
        match self {
            Received::Raw(m) => image_to_gray(m, what),
            Received::Compressed(m) => compressed_to_gray(m, what),
        }
        .map_err(|e| e.to_string())
    }
}

struct Pending {
    stamp_ns: u64,
    message: Received,
}

/// The subscriptions the source reads (made by [`crate::Ros2Node`]).
pub(crate) struct Subscriptions {
    pub images: [ImageSubscription; 2],
    pub infos: [Subscription<CameraInfo>; 2],
    pub odom: Option<Subscription<Odometry>>,
}

pub struct Ros2Source {
    subs: Subscriptions,
    poll: Poll,
    events: Events,
    options: Ros2SourceOptions,
    stop: Arc<AtomicBool>,
    warn: Warn,
    pending: [VecDeque<Pending>; 2],
    waiting: VecDeque<(Pending, Pending)>,
    info: [Option<CameraInfo>; 2],
    calibration: Option<(CameraInfo, CameraInfo, StereoCalibration)>,
    poses: VecDeque<(u64, RobotPose)>,
    skipped: BTreeMap<String, usize>,
    warned: BTreeSet<String>,
    dropped: usize,
    frames: usize,
    decode_ms: Option<f64>,
    description: String,
}

impl Ros2Source {
    pub(crate) fn new(
        mut subs: Subscriptions,
        options: Ros2SourceOptions,
        stop: Arc<AtomicBool>,
        warn: Warn,
        description: String,
    ) -> Result<Self, crate::Ros2Error> {
        let poll = Poll::new().map_err(crate::Ros2Error::Poll)?;
        {
            let r = poll.registry();
            let reg = |e: std::io::Error| crate::Ros2Error::Poll(e);
            for (i, s) in subs.images.iter_mut().enumerate() {
                match s {
                    ImageSubscription::Raw(s) => r.register(s, Token(i), Interest::READABLE),
                    ImageSubscription::Compressed(s) => r.register(s, Token(i), Interest::READABLE),
                }
                .map_err(reg)?;
            }
            for (i, s) in subs.infos.iter_mut().enumerate() {
                r.register(s, Token(2 + i), Interest::READABLE)
                    .map_err(reg)?;
            }
            if let Some(s) = subs.odom.as_mut() {
                r.register(s, Token(4), Interest::READABLE).map_err(reg)?;
            }
        }
        Ok(Self {
            subs,
            poll,
            events: Events::with_capacity(16),
            options,
            stop,
            warn,
            pending: [VecDeque::new(), VecDeque::new()],
            waiting: VecDeque::new(),
            info: [None, None],
            calibration: None,
            poses: VecDeque::new(),
            skipped: BTreeMap::new(),
            warned: BTreeSet::new(),
            dropped: 0,
            frames: 0,
            decode_ms: None,
            description,
        })
    }

    fn skip(&mut self, reason: String) {
        *self.skipped.entry(reason.clone()).or_insert(0) += 1;
        if self.warned.insert(reason.clone()) {
            (self.warn)(&format!(
                "{reason} (counted in skip_reasons; warned once per cause)"
            ));
        }
    }

    fn topic(&self, side: usize) -> &str {
        let t = &self.options.topics;
        if side == 0 {
            &t.left
        } else {
            &t.right
        }
    }

    fn read_failed(&mut self, what: &str, e: ReadError) {
        self.skip(format!("{what}: message not read: {e}"));
    }

    /// Takes every message that has arrived: odometry and CameraInfos first, then the
    /// images, which pair as they come.
    fn drain(&mut self) {
        if let Some(odom) = &self.subs.odom {
            let mut got = Vec::new();
            let mut failed = Vec::new();
            loop {
                match odom.take() {
                    Ok(Some((m, _))) => got.push(m),
                    Ok(None) => break,
                    Err(e) => {
                        failed.push(e);
                        break;
                    }
                }
            }
            let topic = self.options.odom_topic.clone().unwrap_or_default();
            for e in failed {
                self.read_failed(&topic, e);
            }
            for m in got {
                match odometry_pose(&m, &topic) {
                    Ok(pose) => {
                        self.poses.push_back((m.header.stamp.as_nanos(), pose));
                        if self.poses.len() > MAX_POSES {
                            self.poses.pop_front();
                        }
                    }
                    Err(e) => self.skip(e.to_string()),
                }
            }
        }
        for side in 0..2 {
            loop {
                match self.subs.infos[side].take() {
                    Ok(Some((m, _))) => self.info[side] = Some(m),
                    Ok(None) => break,
                    Err(e) => {
                        let what = if side == 0 {
                            self.options.topics.left_info.clone()
                        } else {
                            self.options.topics.right_info.clone()
                        };
                        self.read_failed(&what, e);
                        break;
                    }
                }
            }
        }
        for side in 0..2 {
            loop {
                let taken = match &self.subs.images[side] {
                    ImageSubscription::Raw(s) => s.take().map(|m| m.map(|(m, _)| Received::Raw(m))),
                    ImageSubscription::Compressed(s) => {
                        s.take().map(|m| m.map(|(m, _)| Received::Compressed(m)))
                    }
                };
                match taken {
                    Ok(Some(m)) => self.take_image(side, m),
                    Ok(None) => break,
                    Err(e) => {
                        let what = self.topic(side).to_string();
                        self.read_failed(&what, e);
                        break;
                    }
                }
            }
        }
    }

    /// Pairs an image with the other side's by stamp.
    fn take_image(&mut self, side: usize, message: Received) {
        let stamp_ns = message.header().stamp.as_nanos();
        let other = 1 - side;
        let tolerance = self.options.sync_tolerance_ns;
        let best = self.pending[other]
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.stamp_ns.abs_diff(stamp_ns)))
            .filter(|&(_, d)| d <= tolerance)
            .min_by_key(|&(_, d)| d)
            .map(|(i, _)| i);
        let this = Pending { stamp_ns, message };
        let Some(i) = best else {
            if self.pending[side].len() == MAX_PENDING {
                self.pending[side].pop_front();
                self.skip(UNPAIRED.into());
            }
            self.pending[side].push_back(this);
            return;
        };
        // the match and everything older on the other side leave; the older ones never pair
        let mut older: Vec<Pending> = self.pending[other].drain(..=i).collect();
        let Some(matched) = older.pop() else {
            return;
        };
        for _ in older {
            self.skip(UNPAIRED.into());
        }
        self.waiting.push_back(if side == 0 {
            (this, matched)
        } else {
            (matched, this)
        });
        if self.waiting.len() > MAX_WAITING {
            self.waiting.pop_front();
            self.skip(NO_INFO.into());
        }
    }

    /// The calibration of the current CameraInfos (rebuilt only when they change).
    fn current_calibration(&mut self) -> Result<StereoCalibration, String> {
        let (Some(l), Some(r)) = (&self.info[0], &self.info[1]) else {
            return Err(NO_INFO.into());
        };
        if let Some((cl, cr, calib)) = &self.calibration {
            if cl.same_camera(l) && cr.same_camera(r) {
                return Ok(calib.clone());
            }
        }
        let t = &self.options.topics;
        let calib = stereo_calibration(
            l,
            r,
            [t.left_info.as_str(), t.right_info.as_str()],
            self.options.rectified,
        )
        .map_err(|e| format!("CameraInfo: {e}"))?;
        self.calibration = Some((l.clone(), r.clone(), calib.clone()));
        Ok(calib)
    }

    /// The frame of a pair, or the reason it is skipped.
    fn frame(&mut self, left: Pending, right: Pending) -> Result<SourceFrame, String> {
        let left_image = left.message.gray(self.topic(0))?;
        let right_image = right.message.gray(self.topic(1))?;
        // the sizes first: a mismatch is the reason, whatever the CameraInfo says
        if let Some(reason) = pair_mismatch(&left_image, &right_image, None) {
            return Err(reason);
        }
        let calibration = self.current_calibration()?;
        if let Some(reason) = pair_mismatch(&left_image, &right_image, Some(&calibration)) {
            return Err(reason);
        }
        let pose = nearest_pose(self.poses.iter().copied(), left.stamp_ns);
        if self.options.odom_topic.is_some() && pose.is_none() {
            return Err(format!(
                "no odometry within {} ms of the pair's stamp",
                MAX_POSE_GAP_NS / 1_000_000
            ));
        }
        let name = format!("frame_{:06}", self.frames);
        self.frames += 1;
        let frame_id = self.info[0]
            .as_ref()
            .map(|i| i.header.frame_id.clone())
            .unwrap_or_default();
        Ok(SourceFrame {
            pair: StereoPair {
                name: name.clone(),
                left: left_image,
                right: right_image,
                calibration: Some(calibration),
                left_path: None,
                right_path: None,
            },
            name,
            // a live source is paced by its arrivals: each frame is due at once (the loop's
            // real-time wait is for recordings)
            stamp_s: 0.0,
            stamp_ns: left.stamp_ns,
            frame_id,
            pose,
        })
    }

    /// The newest pair whose CameraInfos are known; older complete pairs are dropped
    /// (the engine fell behind: the latest pair wins).
    fn newest_ready(&mut self) -> Option<(Pending, Pending)> {
        if self.info[0].is_none() || self.info[1].is_none() {
            return None;
        }
        let newest = self.waiting.pop_back()?;
        self.dropped += self.waiting.len();
        self.waiting.clear();
        Some(newest)
    }
}

impl FrameSource for Ros2Source {
    fn next_frame(&mut self) -> Option<Result<SourceFrame, PipelineError>> {
        loop {
            let stopped = self.stop.load(Ordering::SeqCst)
                || self.options.max_frames.is_some_and(|n| self.frames >= n);
            if stopped {
                // the images still waiting for their other half never paired
                let unpaired = self.pending[0].len() + self.pending[1].len();
                self.pending = [VecDeque::new(), VecDeque::new()];
                for _ in 0..unpaired {
                    self.skip(UNPAIRED.into());
                }
                return None;
            }
            self.drain();
            if let Some((left, right)) = self.newest_ready() {
                let t = Instant::now();
                let frame = self.frame(left, right);
                self.decode_ms = Some(t.elapsed().as_secs_f64() * 1e3);
                match frame {
                    Ok(frame) => return Some(Ok(frame)),
                    Err(reason) => {
                        self.skip(reason);
                        continue;
                    }
                }
            }
            match self.poll.poll(&mut self.events, Some(STOP_POLL)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Some(Err(PipelineError::Live {
                        source_name: self.description.clone(),
                        problem: format!("polling the subscriptions: {e}"),
                    }))
                }
            }
        }
    }

    fn len_hint(&self) -> usize {
        self.options.max_frames.unwrap_or(0)
    }

    fn skipped(&self) -> BTreeMap<String, usize> {
        self.skipped.clone()
    }

    fn dropped(&self) -> usize {
        self.dropped
    }

    fn last_decode_ms(&self) -> Option<f64> {
        self.decode_ms
    }

    fn describe(&self) -> String {
        self.description.clone()
    }

    fn fused_grid(&self, params: &TerrainParams) -> Option<Result<GridGeometry, TerrainError>> {
        self.options
            .odom_topic
            .as_ref()
            .map(|_| live_grid(params, self.options.map_radius_m))
    }
}
