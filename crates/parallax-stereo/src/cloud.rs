//! Disparity → 3-D points: the left camera optical frame (x right, y down, z forward)
//! and the ground frame (x right, y forward, z up, origin on the ground below the left
//! camera) for a camera at a height, pitched down by a tilt. Clouds are organised (one
//! point per pixel); invalid pixels are NaN and skipped by the PLY writer.

use parallax_image::{GrayImage, Image};

use crate::calib::RectifiedGeometry;
use crate::error::StereoError;

/// The frame a cloud's coordinates are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CloudFrame {
    /// Left camera optical frame: x right, y down, z forward (metres).
    CameraOptical,
    /// Ground frame: x right, y forward, z up, origin on the ground below the left camera.
    Ground,
}

impl CloudFrame {
    pub fn name(self) -> &'static str {
        match self {
            Self::CameraOptical => "camera_optical",
            Self::Ground => "ground",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "camera_optical" => Some(Self::CameraOptical),
            "ground" => Some(Self::Ground),
            _ => None,
        }
    }
}

/// An organised point cloud: `width x height` points, NaN where there is none.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    pub width: usize,
    pub height: usize,
    /// Row-major points in metres.
    pub points: Vec<[f32; 3]>,
    /// Optional grey level per point.
    pub intensity: Option<Vec<u8>>,
    pub frame: CloudFrame,
}

impl PointCloud {
    /// An unorganised cloud (height 1).
    pub fn from_points(
        points: Vec<[f32; 3]>,
        intensity: Option<Vec<u8>>,
        frame: CloudFrame,
    ) -> Self {
        Self {
            width: points.len(),
            height: 1,
            points,
            intensity,
            frame,
        }
    }

    /// The points with finite coordinates, with their intensity.
    pub fn valid(&self) -> impl Iterator<Item = ([f32; 3], Option<u8>)> + '_ {
        self.points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.iter().all(|v| v.is_finite()))
            .map(|(i, p)| (*p, self.intensity.as_ref().map(|v| v[i])))
    }

    /// Number of valid points.
    pub fn valid_count(&self) -> usize {
        self.valid().count()
    }
}

/// Camera pose over flat ground: height of the left camera's optical centre and its
/// downward pitch.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroundPose {
    pub camera_height_m: f64,
    /// Downward pitch of the optical axis, degrees (0 = horizontal, 90 = straight down).
    pub tilt_deg: f64,
}

/// Largest |tilt| of a [`GroundPose`], degrees: beyond straight down the camera is upside down.
pub const MAX_TILT_DEG: f64 = 90.0;

impl GroundPose {
    /// Errors unless the height is finite and positive and the tilt is finite and within
    /// ±[`MAX_TILT_DEG`].
    pub fn validate(&self) -> Result<(), StereoError> {
        if !(self.camera_height_m.is_finite() && self.camera_height_m > 0.0) {
            return Err(StereoError::Param {
                name: "camera_height_m",
                value: self.camera_height_m.to_string(),
                allowed: "a finite height above the ground > 0 m".into(),
            });
        }
        if !(self.tilt_deg.is_finite() && self.tilt_deg.abs() <= MAX_TILT_DEG) {
            return Err(StereoError::Param {
                name: "tilt_deg",
                value: self.tilt_deg.to_string(),
                allowed: format!("a downward pitch in [-{MAX_TILT_DEG}, {MAX_TILT_DEG}] degrees"),
            });
        }
        Ok(())
    }

    /// `point_in_ground` from `point_in_camera` (optical frame).
    /// (The transform of [`parallax_image::frames`], shared with the terrain mapper.)
    pub fn ground_from_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let r = parallax_image::frames::ground_rotation_from_tilt(self.tilt_deg);
        let dot = |row: &[f64; 3]| row[0] * p[0] + row[1] * p[1] + row[2] * p[2];
        [dot(&r[0]), dot(&r[1]), dot(&r[2]) + self.camera_height_m]
    }
}

const NAN3: [f32; 3] = [f32::NAN; 3];

/// Reprojects a disparity map (left image, pixels, non-finite = none) into the left camera
/// optical frame with the rectified geometry; `intensity` (the rectified left image)
/// is attached when given.
pub fn disparity_to_points_camera(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
) -> Result<PointCloud, StereoError> {
    let (w, h) = (disparity.width(), disparity.height());
    if geometry.width != 0 && (geometry.width != w || geometry.height != h) {
        return Err(StereoError::Param {
            name: "disparity size",
            value: format!("{w}x{h}"),
            allowed: format!("the rectified size {}x{}", geometry.width, geometry.height),
        });
    }
    if let Some(img) = intensity {
        if !img.same_size(disparity) {
            return Err(StereoError::Param {
                name: "intensity size",
                value: format!("{}x{}", img.width(), img.height()),
                allowed: format!("the disparity size {w}x{h}"),
            });
        }
    }
    if !(geometry.f_px > 0.0 && geometry.fy_px > 0.0 && geometry.baseline_m > 0.0) {
        return Err(StereoError::Param {
            name: "geometry",
            value: format!(
                "f = {} px, baseline = {} m",
                geometry.f_px, geometry.baseline_m
            ),
            allowed: "positive focal length and baseline".into(),
        });
    }
    let mut points = Vec::with_capacity(w * h);
    for y in 0..h {
        for (x, &d) in disparity.row(y).iter().enumerate() {
            points.push(match geometry.depth_m(f64::from(d)) {
                Some(z) => [
                    ((x as f64 - geometry.cx_px) * z / geometry.f_px) as f32,
                    ((y as f64 - geometry.cy_px) * z / geometry.fy_px) as f32,
                    z as f32,
                ],
                None => NAN3,
            });
        }
    }
    Ok(PointCloud {
        width: w,
        height: h,
        points,
        intensity: intensity.map(|i| i.data().to_vec()),
        frame: CloudFrame::CameraOptical,
    })
}

/// Converts a camera-frame cloud to the ground frame.
pub fn camera_to_ground(cloud: &PointCloud, pose: &GroundPose) -> PointCloud {
    let points = cloud
        .points
        .iter()
        .map(|p| {
            if p.iter().all(|v| v.is_finite()) {
                let g =
                    pose.ground_from_camera([f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]);
                [g[0] as f32, g[1] as f32, g[2] as f32]
            } else {
                NAN3
            }
        })
        .collect();
    PointCloud {
        points,
        frame: CloudFrame::Ground,
        ..cloud.clone()
    }
}

/// [`disparity_to_points_camera`] followed by [`camera_to_ground`].
pub fn disparity_to_points_ground(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    pose: &GroundPose,
    intensity: Option<&GrayImage>,
) -> Result<PointCloud, StereoError> {
    Ok(camera_to_ground(
        &disparity_to_points_camera(disparity, geometry, intensity)?,
        pose,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> RectifiedGeometry {
        RectifiedGeometry {
            width: 4,
            height: 3,
            f_px: 100.0,
            fy_px: 100.0,
            cx_px: 2.0,
            cy_px: 1.0,
            doffs_px: 0.0,
            baseline_m: 0.1,
        }
    }

    #[test]
    fn reprojection_follows_z_equals_fb_over_d() {
        let mut d = Image::new(4, 3, f32::INFINITY);
        d.set(3, 2, 5.0);
        let c = disparity_to_points_camera(&d, &geometry(), None).unwrap();
        assert_eq!(c.valid_count(), 1);
        let p = c.points[2 * 4 + 3];
        assert!((p[2] - 2.0).abs() < 1e-6, "{p:?}");
        assert!(
            (p[0] - 0.02).abs() < 1e-6 && (p[1] - 0.02).abs() < 1e-6,
            "{p:?}"
        );
        assert!(c.points[0][0].is_nan());
    }

    #[test]
    fn ground_frame_puts_the_optical_axis_forward_and_down() {
        let level = GroundPose {
            camera_height_m: 1.5,
            tilt_deg: 0.0,
        };
        let g = level.ground_from_camera([0.0, 0.0, 4.0]);
        assert!((g[1] - 4.0).abs() < 1e-12 && (g[2] - 1.5).abs() < 1e-12);
        let down = GroundPose {
            camera_height_m: 1.5,
            tilt_deg: 90.0,
        };
        let g = down.ground_from_camera([0.0, 0.0, 1.5]);
        assert!(g[1].abs() < 1e-12 && g[2].abs() < 1e-12, "{g:?}");
        // A ground point seen with a 30° tilt lands at z = 0.
        let tilted = GroundPose {
            camera_height_m: 1.0,
            tilt_deg: 30.0,
        };
        let range = 1.0 / 30f64.to_radians().sin();
        let g = tilted.ground_from_camera([0.0, 0.0, range]);
        assert!(g[2].abs() < 1e-12 && (g[1] - range * 30f64.to_radians().cos()).abs() < 1e-12);
    }
}
