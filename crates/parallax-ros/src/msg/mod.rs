//! ROS 2 message types as serde structs, field for field in the order of their `.msg`
//! definitions (CDR has no field names: the order is the format). Each type names itself
//! and its definition through [`RosMessage`]; encoding is [`crate::cdr`]'s.

mod geometry;
mod nav;
mod sensor;
mod stereo;

pub use geometry::{
    Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
pub use nav::{MapMetaData, OccupancyGrid, Odometry};
pub use sensor::{
    CameraInfo, CompressedImage, Image, PointCloud2, PointField, RegionOfInterest,
    POINT_FIELD_FLOAT32,
};
pub use stereo::DisparityImage;

use serde::{Deserialize, Serialize};

/// A message type: its ROS 2 name (`pkg/msg/Type`) and its full definition as rosbag2
/// stores it in an MCAP schema (encoding `ros2msg`: the type's own `.msg` text, then each
/// type it uses after a line of 80 `=` and `MSG: pkg/Type`).
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> {
    const TYPE_NAME: &'static str;
    fn definition() -> String;
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Nanoseconds since the epoch (negative stamps clamp to 0).
    pub fn as_nanos(&self) -> u64 {
        (i64::from(self.sec).max(0) as u64) * 1_000_000_000 + u64::from(self.nanosec)
    }

    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Clone for Header {
    fn clone(&self) -> Self {
        Self {
            stamp: self.stamp,
            frame_id: self.frame_id.clone(),
        }
    }

    /// Keeps `frame_id`'s buffer (messages refilled every frame allocate nothing).
    fn clone_from(&mut self, source: &Self) {
        self.stamp = source.stamp;
        self.frame_id.clone_from(&source.frame_id);
    }
}

/// The `.msg` texts of every type here (comments and constants' docs left out; what a
/// reader needs is the fields).
pub(crate) mod text {
    pub const TIME: &str = "int32 sec\nuint32 nanosec\n";
    pub const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
    pub const IMAGE: &str = "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n";
    pub const COMPRESSED_IMAGE: &str = "std_msgs/Header header\nstring format\nuint8[] data\n";
    pub const ROI: &str =
        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n";
    pub const CAMERA_INFO: &str = "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n";
    pub const POINT_FIELD: &str = "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\nuint32 count\n";
    pub const POINT_CLOUD2: &str = "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n";
    pub const DISPARITY_IMAGE: &str = "std_msgs/Header header\nsensor_msgs/Image image\nfloat32 f\nfloat32 t\nsensor_msgs/RegionOfInterest valid_window\nfloat32 min_disparity\nfloat32 max_disparity\nfloat32 delta_d\n";
    pub const OCCUPANCY_GRID: &str = "std_msgs/Header header\nMapMetaData info\nint8[] data\n";
    pub const MAP_META_DATA: &str = "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin\n";
    pub const ODOMETRY: &str = "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n";
    pub const POSE: &str = "Point position\nQuaternion orientation\n";
    pub const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
    pub const QUATERNION: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
    pub const POSE_WITH_COVARIANCE: &str = "Pose pose\nfloat64[36] covariance\n";
    pub const TWIST_WITH_COVARIANCE: &str = "Twist twist\nfloat64[36] covariance\n";
    pub const TWIST: &str = "Vector3 linear\nVector3 angular\n";
    pub const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
}

/// The line rosbag2 puts between a definition and the next type's.
const SEPARATOR: &str =
    "================================================================================\n";

/// A full definition: `main`, then each `(pkg/Type, text)` dependency in its own section.
pub(crate) fn concatenated(main: &str, deps: &[(&str, &str)]) -> String {
    let mut out = main.to_string();
    for (name, body) in deps {
        out.push_str(SEPARATOR);
        out.push_str("MSG: ");
        out.push_str(name);
        out.push('\n');
        out.push_str(body);
    }
    out
}

pub(crate) const DEP_HEADER: [(&str, &str); 2] = [
    ("std_msgs/Header", text::HEADER),
    ("builtin_interfaces/Time", text::TIME),
];

pub(crate) const DEP_POSE: [(&str, &str); 3] = [
    ("geometry_msgs/Pose", text::POSE),
    ("geometry_msgs/Point", text::POINT),
    ("geometry_msgs/Quaternion", text::QUATERNION),
];
