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
//! Transforms are named `target_from_source` ([`GroundFromCamera`]): `ground_from_camera
//! .apply(p_camera)` is a ground point.

mod error;
mod pose;
mod transform;

pub use error::GeometryError;
pub use pose::{GroundPose, MAX_CAMERA_HEIGHT_M, MAX_TILT_DEG};
pub use transform::GroundFromCamera;
