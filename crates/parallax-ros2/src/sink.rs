//! The node's publishers, on the loop's terrain thread: `NS/disparity`
//! (stereo_msgs/DisparityImage), `NS/points2` (sensor_msgs/PointCloud2, the left optical
//! frame), `/terrain/grid` (nav_msgs/OccupancyGrid, the frame's map) and, with odometry,
//! `/terrain/map` (the fused map), stamped like the input left image, as `parallax run
//! --out-bag` writes them. A message that cannot be sent (a reliable subscriber that stops
//! acknowledging) is counted and warned about once; the node goes on.

use std::collections::{BTreeMap, BTreeSet};

use parallax_pipeline::{FrameResult, FrameSink, PipelineError, DEFAULT_OPTICAL_FRAME};
use parallax_ros::convert::{
    disparity_message_into, occupancy_grid_into, points2_into, DisparityRange, GROUND_FRAME_ID,
    MAP_FRAME_ID,
};
use parallax_ros::msg::{DisparityImage, Header, OccupancyGrid, PointCloud2, Time};
use ros2_client::Publisher;

use crate::source::Warn;

/// The publishers the sink writes to (made by [`crate::Ros2Node`]).
pub(crate) struct Publishers {
    pub disparity: (String, Publisher<DisparityImage>),
    pub points: (String, Publisher<PointCloud2>),
    pub grid: (String, Publisher<OccupancyGrid>),
    pub map: Option<(String, Publisher<OccupancyGrid>)>,
}

pub struct Ros2Sink {
    publishers: Publishers,
    range: DisparityRange,
    warn: Warn,
    warned: BTreeSet<String>,
    sent: BTreeMap<String, u64>,
    failed: BTreeMap<String, u64>,
}

impl Ros2Sink {
    pub(crate) fn new(publishers: Publishers, range: DisparityRange, warn: Warn) -> Self {
        Self {
            publishers,
            range,
            warn,
            warned: BTreeSet::new(),
            sent: BTreeMap::new(),
            failed: BTreeMap::new(),
        }
    }

    fn count<E: std::fmt::Display>(&mut self, topic: &str, result: Result<(), E>) {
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

impl FrameSink for Ros2Sink {
    fn write(&mut self, f: &FrameResult<'_>) -> Result<(), PipelineError> {
        let stamp = Time::from_nanos(f.stamp_ns);
        let header = Header {
            stamp,
            frame_id: if f.frame_id.is_empty() {
                DEFAULT_OPTICAL_FRAME.to_string()
            } else {
                f.frame_id.to_string()
            },
        };
        // the disparity first: it is what the latency is measured on
        let mut disparity = DisparityImage::default();
        disparity_message_into(f.disparity, f.geometry, self.range, &header, &mut disparity);
        let r = self.publishers.disparity.1.publish(disparity);
        let topic = self.publishers.disparity.0.clone();
        self.count(&topic, r.map_err(|e| e.to_string()));

        let mut points = PointCloud2::default();
        points2_into(f.disparity, f.geometry, &header, &mut points);
        let r = self.publishers.points.1.publish(points);
        let topic = self.publishers.points.0.clone();
        self.count(&topic, r.map_err(|e| e.to_string()));

        let mut grid = OccupancyGrid::default();
        occupancy_grid_into(f.map, stamp, GROUND_FRAME_ID, &mut grid);
        let r = self.publishers.grid.1.publish(grid);
        let topic = self.publishers.grid.0.clone();
        self.count(&topic, r.map_err(|e| e.to_string()));

        if let (Some((topic, publisher)), Some(fused)) = (&self.publishers.map, f.fused) {
            let mut map = OccupancyGrid::default();
            occupancy_grid_into(fused, stamp, MAP_FRAME_ID, &mut map);
            let r = publisher.publish(map).map_err(|e| e.to_string());
            let topic = topic.clone();
            self.count(&topic, r);
        }
        Ok(())
    }

    /// Publishes nothing more; the counts are the node's (see [`crate::Ros2Node`]), not a
    /// bag's, so none is returned.
    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        Ok(BTreeMap::new())
    }
}
