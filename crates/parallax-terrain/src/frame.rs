//! Camera optical frame → ground frame ([`GroundFromCamera`]); the frames and the
//! height/tilt transform are defined once in [`parallax_image::frames`] (the stereo
//! engine's `GroundPose` uses the same function).

use crate::TerrainError;

/// A rigid transform ground ← camera: `p_ground = R · p_camera + (0, 0, H)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFromCamera {
    /// Rows are the ground axes (x, y, z) expressed in camera coordinates.
    pub rotation: [[f32; 3]; 3],
    /// Height of the camera centre above the ground, m.
    pub height_m: f32,
}

impl GroundFromCamera {
    /// A level-rolled camera `height_m` above the ground, pitched down by `tilt_deg`.
    pub fn from_height_tilt(height_m: f32, tilt_deg: f32) -> Result<Self, TerrainError> {
        if !height_m.is_finite() {
            return Err(TerrainError::InvalidParam {
                name: "camera_height_m",
                value: f64::from(height_m),
                expected: "a finite height in metres",
            });
        }
        if !(tilt_deg.is_finite() && tilt_deg.abs() < 90.0) {
            return Err(TerrainError::InvalidParam {
                name: "tilt_deg",
                value: f64::from(tilt_deg),
                expected: "a pitch between -90 and 90 degrees (positive looks down)",
            });
        }
        let r = parallax_image::frames::ground_rotation_from_tilt(f64::from(tilt_deg));
        Ok(Self {
            rotation: r.map(|row| row.map(|v| v as f32)),
            height_m,
        })
    }

    /// From a ground plane seen in the camera frame, `normal · p + distance = 0`, with
    /// `normal` pointing up (away from the ground, towards the camera side) and
    /// `distance` the camera's height above it. The ground y axis is the camera's optical
    /// axis projected onto the plane, so roll is removed as well as pitch.
    pub fn from_ground_plane(normal: [f32; 3], distance_m: f32) -> Result<Self, TerrainError> {
        let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
        let bad = |name, value: f32, expected| TerrainError::InvalidParam {
            name,
            value: f64::from(value),
            expected,
        };
        if !(len.is_finite() && len > 0.0) {
            return Err(bad("ground_normal", len, "a non-zero finite normal"));
        }
        if !distance_m.is_finite() {
            return Err(bad("camera_height_m", distance_m, "a finite height"));
        }
        let up = normal.map(|v| v / len);
        // Forward = optical axis (0, 0, 1) minus its component along `up`.
        let mut fwd = [-up[2] * up[0], -up[2] * up[1], 1.0 - up[2] * up[2]];
        let fl = (fwd[0] * fwd[0] + fwd[1] * fwd[1] + fwd[2] * fwd[2]).sqrt();
        if fl.is_nan() || fl <= 1e-6 {
            return Err(bad(
                "ground_normal",
                up[2],
                "a camera that does not look straight along the normal",
            ));
        }
        fwd = fwd.map(|v| v / fl);
        // right = forward × up (x = y × z).
        let right = [
            fwd[1] * up[2] - fwd[2] * up[1],
            fwd[2] * up[0] - fwd[0] * up[2],
            fwd[0] * up[1] - fwd[1] * up[0],
        ];
        Ok(Self {
            rotation: [right, fwd, up],
            height_m: distance_m / len,
        })
    }

    /// The ground point of camera point `p`.
    #[inline]
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.rotation;
        let dot = |row: &[f32; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]), dot(&r[1]), dot(&r[2]) + self.height_m]
    }

    /// Transforms a cloud in place (non-finite points stay non-finite).
    pub fn apply_in_place(&self, points: &mut [[f32; 3]]) {
        for p in points {
            *p = self.apply(*p);
        }
    }

    /// Pitch of the camera below the horizon, degrees (positive looks down).
    pub fn tilt_deg(&self) -> f32 {
        // The optical axis (camera z) in ground coordinates is column 2 of R.
        let r = &self.rotation;
        let (fy, fz) = (r[1][2], r[2][2]);
        (-fz)
            .atan2((r[0][2] * r[0][2] + fy * fy).sqrt())
            .to_degrees()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_camera_maps_optical_axis_forward_and_down_to_ground() {
        let t = GroundFromCamera::from_height_tilt(1.5, 0.0).unwrap();
        assert_eq!(t.apply([0.0, 0.0, 5.0]), [0.0, 5.0, 1.5]);
        assert_eq!(t.apply([1.0, 1.5, 0.0]), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn tilted_camera_sees_its_axis_hit_the_ground() {
        // Pitched down 30° at 1 m: the optical axis meets the ground 2 m along it.
        let t = GroundFromCamera::from_height_tilt(1.0, 30.0).unwrap();
        let g = t.apply([0.0, 0.0, 2.0]);
        assert!(g[2].abs() < 1e-6, "{g:?}");
        assert!((g[1] - 3f32.sqrt()).abs() < 1e-6, "{g:?}");
        assert!((t.tilt_deg() - 30.0).abs() < 1e-4);
    }

    #[test]
    fn ground_plane_constructor_agrees_with_height_and_tilt() {
        let a = GroundFromCamera::from_height_tilt(1.44, 12.0).unwrap();
        // The up axis in camera coordinates is row 2 of R; the plane is up·p + H = 0.
        let b = GroundFromCamera::from_ground_plane(a.rotation[2], 1.44).unwrap();
        for (ra, rb) in a.rotation.iter().zip(&b.rotation) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() < 1e-6, "{a:?} vs {b:?}");
            }
        }
        assert!(GroundFromCamera::from_height_tilt(1.0, 95.0).is_err());
        assert!(GroundFromCamera::from_ground_plane([0.0; 3], 1.0).is_err());
    }
}
