//! `parallax-stereo` owns the stereo engine around the matcher: calibration files,
//! image-pair sources, Bouguet rectification with remap tables, disparity → point
//! clouds (camera and ground frames, PLY), and the instrumented [`StereoEngine`]
//! (rectify → disparity → point cloud, each stage timed).

pub mod calib;
pub mod cloud;
pub mod depth;
pub mod diagnose;
pub mod distortion;
pub mod engine;
mod error;
pub mod instrument;
pub mod ply;
pub mod rectify;
mod remap_simd;
pub mod source;

pub use calib::{
    calibration_from_camera_info, load_calibration, load_calibration_with_cameras, CalibFormat,
    CameraInfoNumbers, CameraIntrinsics, Distortion, DistortionModel, Extrinsics, ImageSize,
    Rectification, RectifiedGeometry, StereoCalibration,
};
pub use cloud::{
    disparity_to_points, disparity_to_points_camera, disparity_to_points_ground,
    disparity_to_points_in_ground, disparity_to_points_into, ground_cloud_from_camera,
    ground_from_rep103, rep103_from_ground, PointCloud,
};
pub use engine::{EngineConfig, Frame, FrameBuffers, StereoEngine, CLOUD_MIN_DISPARITY_PX};
pub use error::{CalibError, StereoError};
pub use instrument::{Instrument, StageTiming};
pub use ply::{read_ply, read_ply_in_frame, write_ply, write_ply_organized, PlyFormat};
pub use rectify::{RectifiedPair, Rectifier, RemapTable};
pub use source::{DatasetSource, FilePairSource, StereoPair, StereoSource};
