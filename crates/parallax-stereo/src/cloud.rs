//! Disparity → 3-D points: the left camera optical frame (x right, y down, z forward)
//! and the ground frame (x right, y forward, z up, origin on the ground below the left
//! camera) for a camera at a height, pitched down by a tilt. Clouds are organised (one
//! point per pixel); invalid pixels are NaN and skipped by the PLY writer.

use parallax_geometry::{GroundFromCamera, GroundPose};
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

/// The ground-frame cloud of a camera-frame cloud (computed in f64).
pub fn ground_cloud_from_camera(
    cloud: &PointCloud,
    ground_from_camera: &GroundFromCamera,
) -> PointCloud {
    let points = cloud
        .points
        .iter()
        .map(|p| {
            if p.iter().all(|v| v.is_finite()) {
                let g = ground_from_camera.apply(p.map(f64::from));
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

/// [`disparity_to_points_camera`] followed by [`ground_cloud_from_camera`].
pub fn disparity_to_points_ground(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    pose: &GroundPose,
    intensity: Option<&GrayImage>,
) -> Result<PointCloud, StereoError> {
    Ok(ground_cloud_from_camera(
        &disparity_to_points_camera(disparity, geometry, intensity)?,
        &GroundFromCamera::from_pose(pose)?,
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
    fn ground_cloud_keeps_invalid_points_invalid_and_moves_the_rest() {
        let mut d = Image::new(4, 3, f32::INFINITY);
        d.set(2, 1, 5.0);
        let pose = GroundPose {
            camera_height_m: 1.0,
            tilt_deg: 30.0,
        };
        let c = disparity_to_points_ground(&d, &geometry(), &pose, None).unwrap();
        assert_eq!(c.frame, CloudFrame::Ground);
        assert_eq!(c.valid_count(), 1);
        // The principal point at 2 m range, pitched 30° down from 1 m: y = 2 cos 30°, z = 0.
        let p = c.points[4 + 2];
        assert!(
            (p[1] - 3f32.sqrt()).abs() < 1e-6 && p[2].abs() < 1e-6,
            "{p:?}"
        );
        let bad = GroundPose {
            camera_height_m: -1.0,
            tilt_deg: 0.0,
        };
        assert!(disparity_to_points_ground(&d, &geometry(), &bad, None).is_err());
    }
}
