//! `parallax-ros2` is Parallax as a live ROS 2 node, in pure Rust: DDS/RTPS with CDR
//! through `ros2-client` on RustDDS, the protocol of the DDS-based rmw layers, with no ROS
//! install; tested against `rclpy` 9 (Kilted) on `rmw_fastrtps_cpp` on the same domain
//! (`rmw_cyclonedds_cpp` not yet tried).
//! [`Ros2Node::open`] joins the domain and gives a [`Ros2Source`] (a
//! `parallax_pipeline::FrameSource`: the stereo topics paired by stamp, the latest pair
//! winning when the engine falls behind, bad input counted and warned about once per
//! cause), a [`Ros2StereoSink`] (a `StereoSink` that publishes `NS/disparity` and
//! `NS/points2` as soon as a pair is matched) and a [`Ros2Sink`] (a `FrameSink` that
//! publishes `/terrain/grid` and, with odometry, `/terrain/map`), which
//! `parallax_pipeline::run_source_with` runs on the same loop as `parallax run`. The
//! messages are `parallax_ros::msg`'s serde types, CDR-encoded by RustDDS.

mod error;
mod names;
mod node;
mod qos;
mod sink;
mod source;

pub use error::Ros2Error;
pub use names::topic_name;
pub use node::{Ros2Node, Ros2NodeOptions};
pub use qos::QosChoice;
pub use sink::{Ros2Sink, Ros2StereoSink};
pub use source::{Ros2Source, Ros2SourceOptions, Warn};
