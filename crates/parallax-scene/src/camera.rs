//! The Hyperion-like stereo rig: two identical pinhole cameras, an ideal rectified
//! pair. The left camera sits at height H above the ground origin, pitched down by
//! the tilt; the right one is offset by the baseline along the camera x axis
//! (= ground x). Pixel (u, v) has its centre at integer coordinates.

use serde::{Deserialize, Serialize};

/// Intrinsics and rig geometry of a scene, as written to `calib.txt`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneCalib {
    pub width: usize,
    pub height: usize,
    pub focal_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    /// cx of the right camera minus cx of the left (Middlebury `doffs`).
    pub doffs_px: f64,
    pub baseline_m: f64,
    pub ndisp: usize,
    /// Rig pose on the ground, when known (rendered scenes, or the extra keys).
    pub camera_height_m: Option<f64>,
    pub tilt_deg: Option<f64>,
}

impl SceneCalib {
    /// The calibration of the same rig after decimating the images by `factor`
    /// (pixel centres move: c' = (c + 0.5)/k − 0.5).
    pub fn decimated(&self, factor: usize) -> SceneCalib {
        let k = factor as f64;
        SceneCalib {
            width: self.width / factor,
            height: self.height / factor,
            focal_px: self.focal_px / k,
            cx_px: (self.cx_px + 0.5) / k - 0.5,
            cy_px: (self.cy_px + 0.5) / k - 0.5,
            doffs_px: self.doffs_px / k,
            baseline_m: self.baseline_m,
            ndisp: self.ndisp.div_ceil(factor),
            camera_height_m: self.camera_height_m,
            tilt_deg: self.tilt_deg,
        }
    }

    /// The rig as the stereo engine's rectified geometry (same focal length on both axes).
    pub fn rectified_geometry(&self) -> parallax_stereo::RectifiedGeometry {
        parallax_stereo::RectifiedGeometry {
            width: self.width,
            height: self.height,
            f_px: self.focal_px,
            fy_px: self.focal_px,
            cx_px: self.cx_px,
            cy_px: self.cy_px,
            doffs_px: self.doffs_px,
            baseline_m: self.baseline_m,
        }
    }

    /// Depth along the optical axis from a disparity: Z = f·b / (d + doffs).
    pub fn depth_m(&self, disparity_px: f64) -> f64 {
        self.focal_px * self.baseline_m / (disparity_px + self.doffs_px)
    }
}

/// A camera of the rig in the ground frame.
#[derive(Clone, Debug)]
pub struct RigCamera {
    pub position_m: [f64; 3],
    /// Camera axes in the ground frame: x right, y down, z forward (optical axis).
    pub x_axis: [f64; 3],
    pub y_axis: [f64; 3],
    pub z_axis: [f64; 3],
    pub focal_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
}

impl RigCamera {
    /// The left (`offset_m` = 0) or right (`offset_m` = baseline) camera.
    pub fn new(calib: &SceneCalib, camera_height_m: f64, tilt_deg: f64, offset_m: f64) -> Self {
        let (s, c) = tilt_deg.to_radians().sin_cos();
        Self {
            position_m: [offset_m, 0.0, camera_height_m],
            x_axis: [1.0, 0.0, 0.0],
            y_axis: [0.0, -s, -c],
            z_axis: [0.0, c, -s],
            focal_px: calib.focal_px,
            cx_px: calib.cx_px,
            cy_px: calib.cy_px,
        }
    }

    /// Ray direction in the ground frame for image point (u, v), scaled so that its
    /// component along the optical axis is 1: the ray parameter t *is* the depth Z.
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        let xn = (u - self.cx_px) / self.focal_px;
        let yn = (v - self.cy_px) / self.focal_px;
        let mut d = [0.0; 3];
        for (k, dk) in d.iter_mut().enumerate() {
            *dk = xn * self.x_axis[k] + yn * self.y_axis[k] + self.z_axis[k];
        }
        d
    }
}

/// Focal length in pixels for a horizontal field of view (eq. 11's f = N_col / (2 tan(Γ/2))).
pub fn focal_from_fov(width: usize, fov_deg: f64) -> f64 {
    width as f64 / (2.0 * (fov_deg.to_radians() / 2.0).tan())
}
