//! The one calibration type of a stereo rig ([`StereoCalibration`]) and its loaders
//! (ROS `camera_info`, OpenCV FileStorage YAML, Middlebury 2014 / ETH3D `calib.txt`,
//! KITTI `calib` and raw `calib_cam_to_cam.txt`, Parallax TOML), auto-detected by
//! [`load_calibration`].
//!
//! Conventions (OpenCV's): `K` is the 3x3 camera matrix in pixels; distortion
//! coefficients are in OpenCV order; the extrinsics `(R, T)` map a point in the left
//! camera frame to the right camera frame, `x_r = R x_l + T`, with `T` in metres;
//! `R1/R2` rotate each camera into the common rectified frame and `P1/P2` project from it.

mod detect;
mod file;
mod kitti;
mod middlebury;
mod model;
mod opencv;
mod ros;
mod toml_format;
mod yaml;

pub use detect::{load_calibration, load_calibration_with_cameras};
pub use kitti::{load_kitti_cam_to_cam, load_kitti_projections};
pub use middlebury::{geometry_to_middlebury, parse_middlebury, MiddleburyFile};
pub use model::{
    CalibFormat, CameraIntrinsics, Distortion, DistortionModel, Extrinsics, ImageSize,
    Rectification, RectifiedGeometry, StereoCalibration, MAX_IMAGE_SIDE_PX,
};
pub use opencv::calibration_to_opencv_yaml;
pub use ros::calibration_to_ros_yaml;
pub use ros::{calibration_from_camera_info, CameraInfoNumbers};
pub use toml_format::calibration_to_toml;
