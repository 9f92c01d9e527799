//! `parallax-ros` owns Parallax's side of ROS 2: the message types it reads and writes
//! ([`msg`]: builtin_interfaces, std_msgs, sensor_msgs, stereo_msgs, nav_msgs,
//! geometry_msgs) as serde structs with their `.msg` definitions, their CDR encoding
//! ([`cdr`]), the conversions to and from Parallax's images, calibrations, disparities,
//! clouds and maps ([`convert`]), and rosbag2 bags with MCAP storage ([`bag`]). Messages
//! and conversions do not depend on the bag, so a live node can use them too.

pub mod bag;
pub mod cdr;
pub mod convert;
mod error;
pub mod msg;

pub use error::RosError;
