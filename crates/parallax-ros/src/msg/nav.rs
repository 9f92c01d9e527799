//! `nav_msgs`: occupancy grids (the terrain maps) and odometry (the robot's pose).

use serde::{Deserialize, Serialize};

use super::geometry::{Pose, PoseWithCovariance, TwistWithCovariance};
use super::{concatenated, text, Header, RosMessage, Time, DEP_HEADER, DEP_POSE};

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    pub map_load_time: Time,
    /// Cell side, m.
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    /// The pose of cell (0, 0)'s corner in the header's frame.
    pub origin: Pose,
}

/// Row-major cells from the origin, 0-100 occupancy, -1 unknown.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    pub header: Header,
    pub info: MapMetaData,
    pub data: Vec<i8>,
}

impl RosMessage for OccupancyGrid {
    const TYPE_NAME: &'static str = "nav_msgs/msg/OccupancyGrid";
    fn definition() -> String {
        let mut deps = DEP_HEADER.to_vec();
        deps.push(("nav_msgs/MapMetaData", text::MAP_META_DATA));
        deps.extend_from_slice(&DEP_POSE);
        concatenated(text::OCCUPANCY_GRID, &deps)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

impl RosMessage for Odometry {
    const TYPE_NAME: &'static str = "nav_msgs/msg/Odometry";
    fn definition() -> String {
        let mut deps = DEP_HEADER.to_vec();
        deps.push((
            "geometry_msgs/PoseWithCovariance",
            text::POSE_WITH_COVARIANCE,
        ));
        deps.extend_from_slice(&DEP_POSE);
        deps.push((
            "geometry_msgs/TwistWithCovariance",
            text::TWIST_WITH_COVARIANCE,
        ));
        deps.push(("geometry_msgs/Twist", text::TWIST));
        deps.push(("geometry_msgs/Vector3", text::VECTOR3));
        concatenated(text::ODOMETRY, &deps)
    }
}
