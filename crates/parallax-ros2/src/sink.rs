//! The node's publishers: `NS/disparity` (stereo_msgs/DisparityImage) and `NS/points2`
//! (sensor_msgs/PointCloud2, the left optical frame) on the loop's stereo thread as soon as
//! a pair is matched ([`Ros2StereoSink`]), then `/terrain/grid` (nav_msgs/OccupancyGrid,
//! the frame's map) and, with odometry, `/terrain/map` (the fused map) on the terrain
//! thread ([`Ros2Sink`]); stamped like the input left image, as `parallax run --out-bag`
//! writes them. A message that cannot be sent (a reliable subscriber that stops
//! acknowledging) is counted and warned about once per cause; the node goes on.

use std::collections::{BTreeMap, BTreeSet};

use parallax_pipeline::{
    FrameResult, FrameSink, PipelineError, StereoResult, StereoSink, DEFAULT_OPTICAL_FRAME,
};
use parallax_ros::convert::{
    disparity_message_into, occupancy_grid_into, points2_into, DisparityRange, GROUND_FRAME_ID,
    MAP_FRAME_ID,
};
use parallax_ros::msg::{DisparityImage, Header, OccupancyGrid, PointCloud2, Time};
use ros2_client::Publisher;

use crate::source::Warn;

/// Counts what was sent and warns once per cause about what was not.
struct Sent {
    warn: Warn,
    warned: BTreeSet<String>,
    sent: BTreeMap<String, u64>,
    failed: BTreeMap<String, u64>,
}

impl Sent {
    fn new(warn: Warn) -> Self {
        Self {
            warn,
            warned: BTreeSet::new(),
            sent: BTreeMap::new(),
            failed: BTreeMap::new(),
        }
    }

    fn count(&mut self, topic: &str, result: Result<(), String>) {
        match result {
            Ok(()) => *self.sent.entry(topic.to_string()).or_insert(0) += 1,
            Err(e) => {
                *self.failed.entry(topic.to_string()).or_insert(0) += 1;
                let cause = format!("{topic}: a message could not be sent: {e}");
                if self.warned.insert(cause.clone()) {
                    (self.warn)(&format!("{cause} (counted; warned once per cause)"));
                }
            }
        }
    }
}

fn header(stamp_ns: u64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: if frame_id.is_empty() {
            DEFAULT_OPTICAL_FRAME.to_string()
        } else {
            frame_id.to_string()
        },
    }
}

/// Publishes each frame's disparity and cloud as soon as it is matched.
pub struct Ros2StereoSink {
    disparity: (String, Publisher<DisparityImage>),
    points: (String, Publisher<PointCloud2>),
    range: DisparityRange,
    sent: Sent,
}

impl Ros2StereoSink {
    pub(crate) fn new(
        disparity: (String, Publisher<DisparityImage>),
        points: (String, Publisher<PointCloud2>),
        range: DisparityRange,
        warn: Warn,
    ) -> Self {
        Self {
            disparity,
            points,
            range,
            sent: Sent::new(warn),
        }
    }
}

impl StereoSink for Ros2StereoSink {
    fn write(&mut self, f: &StereoResult<'_>) -> Result<(), PipelineError> {
        let header = header(f.stamp_ns, f.frame_id);
        // the disparity first: it is what the latency is measured on
        let mut disparity = DisparityImage::default();
        disparity_message_into(f.disparity, f.geometry, self.range, &header, &mut disparity);
        let r = self
            .disparity
            .1
            .publish(disparity)
            .map_err(|e| e.to_string());
        self.sent.count(&self.disparity.0, r);
        let mut points = PointCloud2::default();
        points2_into(f.disparity, f.geometry, &header, &mut points);
        let r = self.points.1.publish(points).map_err(|e| e.to_string());
        self.sent.count(&self.points.0, r);
        Ok(())
    }
}

/// Publishes each frame's map and, with odometry, the fused map.
pub struct Ros2Sink {
    grid: (String, Publisher<OccupancyGrid>),
    map: Option<(String, Publisher<OccupancyGrid>)>,
    sent: Sent,
}

impl Ros2Sink {
    pub(crate) fn new(
        grid: (String, Publisher<OccupancyGrid>),
        map: Option<(String, Publisher<OccupancyGrid>)>,
        warn: Warn,
    ) -> Self {
        Self {
            grid,
            map,
            sent: Sent::new(warn),
        }
    }
}

impl FrameSink for Ros2Sink {
    fn write(&mut self, f: &FrameResult<'_>) -> Result<(), PipelineError> {
        let stamp = Time::from_nanos(f.stamp_ns);
        let mut grid = OccupancyGrid::default();
        occupancy_grid_into(f.map, stamp, GROUND_FRAME_ID, &mut grid);
        let r = self.grid.1.publish(grid).map_err(|e| e.to_string());
        self.sent.count(&self.grid.0, r);
        if let (Some((topic, publisher)), Some(fused)) = (&self.map, f.fused) {
            let mut map = OccupancyGrid::default();
            occupancy_grid_into(fused, stamp, MAP_FRAME_ID, &mut map);
            let r = publisher.publish(map).map_err(|e| e.to_string());
            self.sent.count(topic, r);
        }
        Ok(())
    }

    /// Publishes nothing more; no bag's counts to return.
    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        Ok(BTreeMap::new())
    }
}
