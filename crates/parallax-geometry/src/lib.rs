//! `parallax-geometry` owns the frames shared by the stereo engine and the terrain mapper.
//!
//! Camera optical frame: x right, y down, z forward (SPEC). Ground frame: x right, y
//! forward, z up, origin on the ground directly below the camera centre. With the camera
//! at height H and pitched **down** by the tilt θ (θ > 0 looks at the ground), a camera
//! point (x_c, y_c, z_c) maps to
//!
//! ```text
//! x = x_c
//! y =  z_c·cos θ − y_c·sin θ
//! z =  H − y_c·cos θ − z_c·sin θ
//! ```
//!
//! Transforms are named `target_from_source` ([`GroundFromCamera`], [`RigidTransform`]):
//! `ground_from_camera.apply(p_camera)` is a ground point.
//!
//! Over a drive, [`RobotPose`] is the robot base in the odometry frame (REP-103: x forward,
//! y left, z up; origin on the ground under the left camera, so ground x = −base y,
//! ground y = base x), read from TUM files ([`read_tum_poses`]); [`ground_from_ground`]
//! maps one frame's ground points into another frame's ground frame.

mod error;
mod pose;
mod rigid;
mod trajectory;
mod transform;

pub use error::{GeometryError, PoseLineProblem};
pub use pose::{GroundPose, MAX_CAMERA_HEIGHT_M, MAX_TILT_DEG};
pub use rigid::RigidTransform;
pub use trajectory::{
    format_tum_poses, ground_from_ground, odom_from_ground, parse_tum_poses,
    parse_tum_poses_for_frames, read_tum_poses, read_tum_poses_for_frames, RobotPose,
    QUATERNION_NORM_TOLERANCE,
};
pub use transform::GroundFromCamera;
