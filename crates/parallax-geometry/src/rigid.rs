//! [`RigidTransform`]: a rotation and a translation between two frames, and the fixed
//! relation between the robot base (REP-103) and the Parallax ground frame.

/// `p_target = R · p_source + t`, named `target_from_source` where it is held.
///
/// Kept in f64 (poses in an odometry frame may be kilometres from its origin) with an f32
/// copy for the terrain hot loops; compose in f64 first so the f32 copy of a *relative*
/// transform (small translation) keeps millimetres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidTransform {
    rotation: [[f64; 3]; 3],
    translation_m: [f64; 3],
    rotation_f32: [[f32; 3]; 3],
    translation_m_f32: [f32; 3],
}

/// Rows of the rotation base ← ground: ground (x right, y forward, z up) is base
/// (x forward, y left, z up) as x_ground = −y_base, y_ground = x_base.
const BASE_FROM_GROUND: [[f64; 3]; 3] = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];

impl RigidTransform {
    /// The identity.
    pub const IDENTITY: RigidTransform = RigidTransform {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation_m: [0.0; 3],
        rotation_f32: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation_m_f32: [0.0; 3],
    };

    /// From a rotation matrix (rows; the caller guarantees it is orthonormal, as every
    /// constructor in this crate does) and a translation.
    pub(crate) fn new(rotation: [[f64; 3]; 3], translation_m: [f64; 3]) -> Self {
        Self {
            rotation,
            translation_m,
            rotation_f32: rotation.map(|row| row.map(|v| v as f32)),
            translation_m_f32: translation_m.map(|v| v as f32),
        }
    }

    /// A translation only.
    pub fn from_translation(translation_m: [f64; 3]) -> Self {
        Self::new(Self::IDENTITY.rotation, translation_m)
    }

    /// A rotation by `yaw_deg` about z (counter-clockwise seen from above) then a
    /// translation: the planar motion of a robot on flat ground.
    pub fn planar(translation_m: [f64; 3], yaw_deg: f64) -> Self {
        let (s, c) = yaw_deg.to_radians().sin_cos();
        Self::new([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], translation_m)
    }

    /// The rotation matrix, rows.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        self.rotation
    }

    /// The translation, m: where the source origin lies in the target frame.
    pub fn translation_m(&self) -> [f64; 3] {
        self.translation_m
    }

    /// The target-frame point of source point `p`.
    #[inline]
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let (r, t) = (&self.rotation, &self.translation_m);
        let dot = |row: &[f64; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]) + t[0], dot(&r[1]) + t[1], dot(&r[2]) + t[2]]
    }

    /// [`Self::apply`] in f32 (clouds).
    #[inline]
    pub fn apply_f32(&self, p: [f32; 3]) -> [f32; 3] {
        let (r, t) = (&self.rotation_f32, &self.translation_m_f32);
        let dot = |row: &[f32; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]) + t[0], dot(&r[1]) + t[1], dot(&r[2]) + t[2]]
    }

    /// The f32 rotation rows and translation (for loops that inline the arithmetic).
    pub fn parts_f32(&self) -> ([[f32; 3]; 3], [f32; 3]) {
        (self.rotation_f32, self.translation_m_f32)
    }

    /// The inverse: source ← target.
    pub fn inverse(&self) -> Self {
        let r = &self.rotation;
        let rt = [0, 1, 2].map(|i| [r[0][i], r[1][i], r[2][i]]);
        let t = &self.translation_m;
        let back = rt.map(|row| -(row[0] * t[0] + row[1] * t[1] + row[2] * t[2]));
        Self::new(rt, back)
    }

    /// `a_from_c = a_from_b.compose(&b_from_c)`: apply `b_from_c` first.
    pub fn compose(&self, inner: &RigidTransform) -> Self {
        let (a, b) = (&self.rotation, &inner.rotation);
        let rotation =
            [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()));
        Self::new(rotation, self.apply(inner.translation_m))
    }

    /// Base (REP-103: x forward, y left, z up) ← Parallax ground frame (x right, y forward,
    /// z up). Both origins are the point on the ground under the left camera.
    pub fn base_from_ground() -> Self {
        Self::new(BASE_FROM_GROUND, [0.0; 3])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn ground_right_is_base_minus_y_and_ground_forward_is_base_x() {
        let t = RigidTransform::base_from_ground();
        assert_eq!(t.apply([1.0, 0.0, 0.0]), [0.0, -1.0, 0.0]);
        assert_eq!(t.apply([0.0, 1.0, 0.0]), [1.0, 0.0, 0.0]);
        assert_eq!(t.apply([0.0, 0.0, 1.0]), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn inverse_and_compose_undo_each_other() {
        let a = RigidTransform::planar([3.0, -2.0, 0.5], 37.0);
        let b = RigidTransform::planar([-1.0, 4.0, 0.0], -110.0);
        let p = [0.3, -7.0, 2.0];
        assert!(close(a.inverse().apply(a.apply(p)), p));
        assert!(close(a.compose(&b).apply(p), a.apply(b.apply(p))));
        assert!(close(a.compose(&a.inverse()).apply(p), p));
        let f = a.apply_f32([0.3, -7.0, 2.0]);
        let d = a.apply(p);
        assert!((0..3).all(|k| (f64::from(f[k]) - d[k]).abs() < 1e-5));
    }

    #[test]
    fn planar_yaw_turns_counter_clockwise() {
        let t = RigidTransform::planar([0.0; 3], 90.0);
        assert!(close(t.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
    }
}
