//! The camera pose over flat ground (height and downward tilt), validated in one place.

use crate::GeometryError;

/// Largest |tilt| of a [`GroundPose`], degrees: straight down; beyond it the camera is
/// upside down.
pub const MAX_TILT_DEG: f64 = 90.0;

/// Highest camera a [`GroundPose`] may state, m: far above any robot or mapping drone, and
/// low enough that the f32 copy the terrain mapper uses stays exact to sub-millimetre.
pub const MAX_CAMERA_HEIGHT_M: f64 = 10_000.0;

/// Camera pose over flat ground: height of the left camera's optical centre and its
/// downward pitch (no roll).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroundPose {
    /// Height of the optical centre above the ground, m (> 0).
    pub camera_height_m: f64,
    /// Downward pitch of the optical axis, degrees (0 = horizontal, 90 = straight down).
    pub tilt_deg: f64,
}

impl GroundPose {
    /// Errors unless the height is in (0, [`MAX_CAMERA_HEIGHT_M`]] and the tilt is finite and
    /// within ±[`MAX_TILT_DEG`].
    pub fn validate(&self) -> Result<(), GeometryError> {
        if !(self.camera_height_m > 0.0 && self.camera_height_m <= MAX_CAMERA_HEIGHT_M) {
            return Err(GeometryError::Param {
                name: "camera_height_m",
                value: self.camera_height_m.to_string(),
                allowed: format!("a height above the ground in (0, {MAX_CAMERA_HEIGHT_M}] m"),
            });
        }
        if !(self.tilt_deg.is_finite() && self.tilt_deg.abs() <= MAX_TILT_DEG) {
            return Err(GeometryError::Param {
                name: "tilt_deg",
                value: self.tilt_deg.to_string(),
                allowed: format!("a downward pitch in [-{MAX_TILT_DEG}, {MAX_TILT_DEG}] degrees"),
            });
        }
        Ok(())
    }

    /// Rows of the rotation ground ← camera (the ground axes in camera coordinates) of this
    /// level-rolled camera; `p_ground = R · p_camera + (0, 0, H)`.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let (s, c) = self.tilt_deg.to_radians().sin_cos();
        [[1.0, 0.0, 0.0], [0.0, -s, c], [0.0, -c, -s]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(camera_height_m: f64, tilt_deg: f64) -> GroundPose {
        GroundPose {
            camera_height_m,
            tilt_deg,
        }
    }

    #[test]
    fn accepts_every_pitch_up_to_straight_down_and_refuses_the_rest() {
        for ok in [pose(1.44, 15.0), pose(0.1, -90.0), pose(2.0, 90.0)] {
            assert!(ok.validate().is_ok(), "{ok:?}");
        }
        for (bad, field) in [
            (pose(0.0, 10.0), "camera_height_m"),
            (pose(-1.0, 10.0), "camera_height_m"),
            (pose(f64::NAN, 10.0), "camera_height_m"),
            (pose(1e39, 10.0), "camera_height_m"),
            (pose(1.0, 90.5), "tilt_deg"),
            (pose(1.0, f64::INFINITY), "tilt_deg"),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.starts_with(field), "{bad:?}: {e}");
        }
    }

    #[test]
    fn level_camera_looks_along_ground_y_and_straight_down_along_minus_z() {
        let r = pose(1.0, 0.0).rotation();
        // optical axis (0, 0, 1) → ground forward (0, 1, 0); image down (0, 1, 0) → ground -z
        assert_eq!([r[0][2], r[1][2], r[2][2]], [0.0, 1.0, 0.0]);
        assert_eq!([r[0][1], r[1][1], r[2][1]], [0.0, 0.0, -1.0]);
        let r = pose(1.0, 90.0).rotation();
        assert!((r[2][2] + 1.0).abs() < 1e-12 && r[1][2].abs() < 1e-12);
    }
}
