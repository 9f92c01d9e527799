//! Frame conventions shared by the stereo engine and the terrain mapper.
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

/// Rows of the rotation ground ← camera (the ground axes in camera coordinates) of a
/// level-rolled camera pitched down by `tilt_deg`; `p_ground = R · p_camera + (0, 0, H)`.
pub fn ground_rotation_from_tilt(tilt_deg: f64) -> [[f64; 3]; 3] {
    let (s, c) = tilt_deg.to_radians().sin_cos();
    [[1.0, 0.0, 0.0], [0.0, -s, c], [0.0, -c, -s]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_camera_looks_along_ground_y_and_down_tilt_sees_the_ground() {
        let r = ground_rotation_from_tilt(0.0);
        // optical axis (0, 0, 1) → ground forward (0, 1, 0); image down (0, 1, 0) → ground -z
        assert_eq!([r[0][2], r[1][2], r[2][2]], [0.0, 1.0, 0.0]);
        assert_eq!([r[0][1], r[1][1], r[2][1]], [0.0, 0.0, -1.0]);
        let r = ground_rotation_from_tilt(90.0);
        // straight down: the optical axis is ground -z
        assert!((r[2][2] + 1.0).abs() < 1e-12 && r[1][2].abs() < 1e-12);
    }
}
