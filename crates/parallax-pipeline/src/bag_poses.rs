//! A bag's odometry as the frames' poses: every `nav_msgs/Odometry` on the topic, read in
//! a first pass (so the fused map's grid can span the drive), and the pose nearest a
//! frame's stamp.

use parallax_geometry::RobotPose;
use parallax_ros::bag::BagReader;
use parallax_ros::cdr::decode;
use parallax_ros::convert::odometry_pose;
use parallax_ros::msg::{Odometry, RosMessage};

use crate::error::PipelineError;

/// The farthest an odometry stamp may be from a frame's for its pose, ns.
pub const MAX_POSE_GAP_NS: u64 = 100_000_000;

/// Of `poses` (stamp ns, pose), the one nearest `stamp_ns`, if within [`MAX_POSE_GAP_NS`]:
/// the rule a frame takes its pose by, for bags and live streams alike.
pub fn nearest_pose(
    poses: impl IntoIterator<Item = (u64, RobotPose)>,
    stamp_ns: u64,
) -> Option<RobotPose> {
    poses
        .into_iter()
        .min_by_key(|(s, _)| s.abs_diff(stamp_ns))
        .filter(|(s, _)| s.abs_diff(stamp_ns) <= MAX_POSE_GAP_NS)
        .map(|(_, p)| p)
}

/// The poses of an odometry topic, sorted by stamp.
pub(crate) struct OdometryPoses {
    poses: Vec<RobotPose>,
    stamps_ns: Vec<u64>,
}

impl OdometryPoses {
    /// Every pose, in stamp order.
    pub(crate) fn poses(&self) -> &[RobotPose] {
        &self.poses
    }

    /// The pose nearest `stamp_ns`, if one is within [`MAX_POSE_GAP_NS`].
    pub(crate) fn nearest(&self, stamp_ns: u64) -> Option<RobotPose> {
        let stamps = &self.stamps_ns;
        // sorted: the nearest is one of the two around the stamp
        let i = stamps.partition_point(|&s| s < stamp_ns);
        nearest_pose(
            [i.checked_sub(1), Some(i)]
                .into_iter()
                .flatten()
                .filter(|&k| k < stamps.len())
                .map(|k| (stamps[k], self.poses[k])),
            stamp_ns,
        )
    }
}

/// Every pose on the odometry topic, sorted by stamp (a first pass over the bag; a
/// message that does not decode is left out, a corrupt bag ends the pass and the frames'
/// pass reports it).
pub(crate) fn read_poses(
    reader: &BagReader,
    topic: &str,
    bad: &dyn Fn(String) -> PipelineError,
) -> Result<OdometryPoses, PipelineError> {
    let info = reader.topic(topic).ok_or_else(|| {
        bad(format!(
            "no topic {topic} (the odometry); the bag has: {}",
            reader.topic_list()
        ))
    })?;
    if info.type_name != Odometry::TYPE_NAME {
        return Err(bad(format!(
            "topic {topic} carries {}, not {}",
            info.type_name,
            Odometry::TYPE_NAME
        )));
    }
    let mut poses: Vec<(u64, RobotPose)> = Vec::new();
    for m in reader.messages() {
        let Ok(m) = m else {
            break;
        };
        if *m.topic != *topic {
            continue;
        }
        if let Ok(odom) = decode::<Odometry>(&m.data, topic) {
            if let Ok(pose) = odometry_pose(&odom, topic) {
                poses.push((odom.header.stamp.as_nanos(), pose));
            }
        }
    }
    if poses.is_empty() {
        return Err(bad(format!(
            "topic {topic} has no odometry pose that decodes"
        )));
    }
    poses.sort_by_key(|p| p.0);
    Ok(OdometryPoses {
        poses: poses.iter().map(|p| p.1).collect(),
        stamps_ns: poses.iter().map(|p| p.0).collect(),
    })
}
