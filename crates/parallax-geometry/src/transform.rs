//! [`GroundFromCamera`]: the rigid transform from the camera optical frame to the ground frame.

use crate::{GeometryError, GroundPose};

/// A rigid transform ground ← camera: `p_ground = R · p_camera + (0, 0, H)`.
///
/// Kept in f64 (the stereo engine's clouds) with an f32 copy for the terrain mapper's hot
/// loop, so both crates apply the same numbers at the precision they have always used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFromCamera {
    /// Rows are the ground axes (x, y, z) expressed in camera coordinates.
    rotation: [[f64; 3]; 3],
    height_m: f64,
    rotation_f32: [[f32; 3]; 3],
    height_m_f32: f32,
}

impl GroundFromCamera {
    fn new(rotation: [[f64; 3]; 3], height_m: f64) -> Self {
        Self {
            rotation,
            height_m,
            rotation_f32: rotation.map(|row| row.map(|v| v as f32)),
            height_m_f32: height_m as f32,
        }
    }

    /// The transform of a validated [`GroundPose`] (level roll, pitched down by its tilt).
    pub fn from_pose(pose: &GroundPose) -> Result<Self, GeometryError> {
        pose.validate()?;
        Ok(Self::new(pose.rotation(), pose.camera_height_m))
    }

    /// [`Self::from_pose`] of a camera `camera_height_m` above the ground pitched down by
    /// `tilt_deg`.
    pub fn from_height_tilt(camera_height_m: f64, tilt_deg: f64) -> Result<Self, GeometryError> {
        Self::from_pose(&GroundPose {
            camera_height_m,
            tilt_deg,
        })
    }

    /// From a ground plane seen in the camera frame, `normal · p + distance = 0`, with
    /// `normal` pointing up (away from the ground, towards the camera side) and
    /// `distance` the camera's height above it. The ground y axis is the camera's optical
    /// axis projected onto the plane, so roll is removed as well as pitch. (Computed in f32,
    /// the precision of the fitted plane.)
    pub fn from_ground_plane(normal: [f32; 3], distance_m: f32) -> Result<Self, GeometryError> {
        let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
        let bad = |name, value: f32, allowed: &str| GeometryError::Param {
            name,
            value: value.to_string(),
            allowed: allowed.to_string(),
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
        let rotation = [right, fwd, up].map(|row| row.map(f64::from));
        Ok(Self::new(rotation, f64::from(distance_m / len)))
    }

    /// Rows are the ground axes (x, y, z) expressed in camera coordinates.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        self.rotation
    }

    /// Height of the camera centre above the ground, m.
    pub fn camera_height_m(&self) -> f64 {
        self.height_m
    }

    /// The ground point of camera point `p`.
    #[inline]
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let dot = |row: &[f64; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]), dot(&r[1]), dot(&r[2]) + self.height_m]
    }

    /// [`Self::apply`] in f32 (the terrain mapper's clouds).
    #[inline]
    pub fn apply_f32(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.rotation_f32;
        let dot = |row: &[f32; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]), dot(&r[1]), dot(&r[2]) + self.height_m_f32]
    }

    /// Transforms an f32 cloud in place (non-finite points stay non-finite).
    pub fn apply_in_place(&self, points: &mut [[f32; 3]]) {
        for p in points {
            *p = self.apply_f32(*p);
        }
    }

    /// Pitch of the camera below the horizon, degrees (positive looks down).
    pub fn tilt_deg(&self) -> f64 {
        // The optical axis (camera z) in ground coordinates is column 2 of R.
        let r = &self.rotation_f32;
        let (fy, fz) = (r[1][2], r[2][2]);
        f64::from(
            (-fz)
                .atan2((r[0][2] * r[0][2] + fy * fy).sqrt())
                .to_degrees(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The frame convention written out by hand (the crate docs' equations), independent of
    /// [`GroundPose::rotation`].
    fn by_hand(h: f64, tilt_deg: f64, p: [f64; 3]) -> [f64; 3] {
        let t = tilt_deg.to_radians();
        [
            p[0],
            p[2] * t.cos() - p[1] * t.sin(),
            h - p[1] * t.cos() - p[2] * t.sin(),
        ]
    }

    #[test]
    fn level_camera_maps_optical_axis_forward_and_image_down_to_the_ground() {
        let t = GroundFromCamera::from_height_tilt(1.5, 0.0).unwrap();
        assert_eq!(t.apply_f32([0.0, 0.0, 5.0]), [0.0, 5.0, 1.5]);
        assert_eq!(t.apply_f32([1.0, 1.5, 0.0]), [1.0, 0.0, 0.0]);
        assert_eq!(t.apply([0.0, 0.0, 4.0]), [0.0, 4.0, 1.5]);
    }

    #[test]
    fn tilted_camera_sees_its_axis_hit_the_ground() {
        // Pitched down 30° at 1 m: the optical axis meets the ground 2 m along it.
        let t = GroundFromCamera::from_height_tilt(1.0, 30.0).unwrap();
        let g = t.apply_f32([0.0, 0.0, 2.0]);
        assert!(g[2].abs() < 1e-6, "{g:?}");
        assert!((g[1] - 3f32.sqrt()).abs() < 1e-6, "{g:?}");
        assert!((t.tilt_deg() - 30.0).abs() < 1e-4);
        // Straight down: the point 1.5 m along the axis is the ground below the camera.
        let down = GroundFromCamera::from_height_tilt(1.5, 90.0).unwrap();
        let g = down.apply([0.0, 0.0, 1.5]);
        assert!(g[1].abs() < 1e-12 && g[2].abs() < 1e-12, "{g:?}");
    }

    #[test]
    fn ground_plane_constructor_agrees_with_height_and_tilt() {
        let a = GroundFromCamera::from_height_tilt(1.44, 12.0).unwrap();
        // The up axis in camera coordinates is row 2 of R; the plane is up·p + H = 0.
        let b = GroundFromCamera::from_ground_plane(a.rotation_f32[2], 1.44).unwrap();
        for (ra, rb) in a.rotation().iter().zip(&b.rotation()) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() < 1e-6, "{a:?} vs {b:?}");
            }
        }
        assert!(GroundFromCamera::from_height_tilt(1.0, 95.0).is_err());
        assert!(GroundFromCamera::from_height_tilt(0.0, 10.0).is_err());
        assert!(GroundFromCamera::from_ground_plane([0.0; 3], 1.0).is_err());
        assert!(GroundFromCamera::from_ground_plane([0.0, 0.0, 1.0], 1.0).is_err());
    }

    proptest! {
        /// Both precisions follow the convention written out by hand, for any valid pose.
        #[test]
        fn both_precisions_follow_the_frame_convention(
            h in 0.05f64..5.0,
            tilt in -90.0f64..=90.0,
            p in prop::array::uniform3(-20.0f64..20.0),
        ) {
            let t = GroundFromCamera::from_height_tilt(h, tilt).unwrap();
            let want = by_hand(h, tilt, p);
            let got = t.apply(p);
            let got32 = t.apply_f32(p.map(|v| v as f32));
            for k in 0..3 {
                prop_assert!((got[k] - want[k]).abs() < 1e-9, "{got:?} vs {want:?}");
                prop_assert!((f64::from(got32[k]) - want[k]).abs() < 1e-4, "{got32:?} vs {want:?}");
            }
        }
    }
}
