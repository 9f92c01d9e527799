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
    /// The same ground frame in ROS REP-103 axes (a robot base): x forward, y left, z up,
    /// same origin.
    GroundRep103,
}

impl CloudFrame {
    pub fn name(self) -> &'static str {
        match self {
            Self::CameraOptical => "camera_optical",
            Self::Ground => "ground",
            Self::GroundRep103 => "ground_rep103",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "camera_optical" => Some(Self::CameraOptical),
            "ground" => Some(Self::Ground),
            "ground_rep103" => Some(Self::GroundRep103),
            _ => None,
        }
    }
}

/// A ground-frame point (x right, y forward, z up) in REP-103 axes (x forward, y left,
/// z up), as `RigidTransform::base_from_ground` maps it.
pub fn rep103_from_ground(p: [f32; 3]) -> [f32; 3] {
    [p[1], -p[0], p[2]]
}

/// The inverse of [`rep103_from_ground`].
pub fn ground_from_rep103(p: [f32; 3]) -> [f32; 3] {
    [-p[1], p[0], p[2]]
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

    /// The cloud in `frame`, for the ground frame's two axis conventions
    /// ([`CloudFrame::Ground`] ↔ [`CloudFrame::GroundRep103`]); `None` for a change to or
    /// from the camera frame (that needs the camera's pose).
    pub fn in_ground_axes(mut self, frame: CloudFrame) -> Option<Self> {
        let convert: fn([f32; 3]) -> [f32; 3] = match (self.frame, frame) {
            (a, b) if a == b => return Some(self),
            (CloudFrame::Ground, CloudFrame::GroundRep103) => rep103_from_ground,
            (CloudFrame::GroundRep103, CloudFrame::Ground) => ground_from_rep103,
            _ => return None,
        };
        for p in &mut self.points {
            *p = convert(*p);
        }
        self.frame = frame;
        Some(self)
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
    check_inputs(disparity, geometry, intensity)?;
    Ok(reproject(
        disparity,
        geometry,
        intensity,
        None,
        f64::INFINITY,
    ))
}

/// The disparity has the rectified size, the intensity the disparity's, and the geometry
/// a positive focal length and baseline.
fn check_inputs(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
) -> Result<(), StereoError> {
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
    Ok(())
}

/// [`disparity_to_points_camera`] straight into the ground frame: one pass with the camera
/// → ground transform composed into the per-pixel ray (`g = z · R·ray + t`, the ray
/// `((x − cx)/f, (y − cy)/fy, 1)` split into a per-column and a per-row part), so no
/// trigonometry and no second pass over the points.
pub fn disparity_to_points_in_ground(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
    ground_from_camera: &GroundFromCamera,
) -> Result<PointCloud, StereoError> {
    check_inputs(disparity, geometry, intensity)?;
    Ok(reproject(
        disparity,
        geometry,
        intensity,
        Some(ground_from_camera),
        f64::INFINITY,
    ))
}

/// The cloud the engine makes: camera frame, or ground frame with `ground`, without the
/// points farther than `max_range_m` (depth along the optical axis, metres; infinite = all):
/// a far tail of a few px of disparity would otherwise put points hundreds of metres away.
pub fn disparity_to_points(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
    ground: Option<&GroundFromCamera>,
    max_range_m: f64,
) -> Result<PointCloud, StereoError> {
    let mut out = PointCloud::default();
    disparity_to_points_into(
        disparity,
        geometry,
        intensity,
        ground,
        max_range_m,
        &mut out,
        &mut Vec::new(),
    )?;
    Ok(out)
}

/// [`disparity_to_points`] into `out`, reusing its points and intensity (no allocation
/// once they have the disparity's size); `ray_x` is scratch kept by the caller.
pub fn disparity_to_points_into(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
    ground: Option<&GroundFromCamera>,
    max_range_m: f64,
    out: &mut PointCloud,
    ray_x: &mut Vec<f32>,
) -> Result<(), StereoError> {
    check_inputs(disparity, geometry, intensity)?;
    if max_range_m.is_nan() || max_range_m <= 0.0 {
        return Err(StereoError::Param {
            name: "max_range_m",
            value: max_range_m.to_string(),
            allowed: "a positive number of metres (inf = no limit)".into(),
        });
    }
    reproject_into(
        disparity,
        geometry,
        intensity,
        ground,
        max_range_m,
        out,
        ray_x,
    );
    Ok(())
}

/// The reprojection of a checked disparity map, in f32: camera frame, or ground frame
/// with `ground`.
fn reproject(
    disparity: &Image<f32>,
    g: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
    ground: Option<&GroundFromCamera>,
    max_range_m: f64,
) -> PointCloud {
    let mut out = PointCloud {
        width: 0,
        height: 0,
        points: Vec::new(),
        intensity: None,
        frame: CloudFrame::CameraOptical,
    };
    reproject_into(
        disparity,
        g,
        intensity,
        ground,
        max_range_m,
        &mut out,
        &mut Vec::new(),
    );
    out
}

/// [`reproject`] into `out`'s buffers.
fn reproject_into(
    disparity: &Image<f32>,
    g: &RectifiedGeometry,
    intensity: Option<&GrayImage>,
    ground: Option<&GroundFromCamera>,
    max_range_m: f64,
    out: &mut PointCloud,
    ray_x: &mut Vec<f32>,
) {
    let (w, h) = (disparity.width(), disparity.height());
    let fb = (g.f_px * g.baseline_m) as f32;
    let doffs = g.doffs_px as f32;
    // z = fb / (d + doffs) <= max  <=>  d + doffs >= fb / max (0 for no limit)
    let min_denom = (g.f_px * g.baseline_m / max_range_m).max(0.0) as f32;
    ray_x.clear();
    ray_x.extend((0..w).map(|x| ((x as f64 - g.cx_px) / g.f_px) as f32));
    // the transform's columns (camera axes in the ground frame) and offset
    let (r, t) = match ground {
        Some(gc) => {
            let r = gc.rotation();
            let col = |j: usize| [r[0][j] as f32, r[1][j] as f32, r[2][j] as f32];
            (
                [col(0), col(1), col(2)],
                [0.0, 0.0, gc.camera_height_m() as f32],
            )
        }
        None => (
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [0.0; 3],
        ),
    };
    let points = &mut out.points;
    points.clear();
    points.resize(w * h, NAN3);
    for (y, out) in points.chunks_exact_mut(w.max(1)).enumerate().take(h) {
        let ray_y = ((y as f64 - g.cy_px) / g.fy_px) as f32;
        // R · (0, ray_y, 1): the part of R·ray shared by the row
        let base = [0, 1, 2].map(|k| r[1][k] * ray_y + r[2][k]);
        for ((p, &d), &ax) in out.iter_mut().zip(disparity.row(y)).zip(ray_x.iter()) {
            let denom = d + doffs;
            if d.is_finite() && denom > 0.0 && denom >= min_denom {
                let z = fb / denom;
                *p = [0, 1, 2].map(|k| z * (ax * r[0][k] + base[k]) + t[k]);
            }
        }
    }
    out.width = w;
    out.height = h;
    match (intensity, &mut out.intensity) {
        (Some(i), Some(kept)) => {
            kept.clear();
            kept.extend_from_slice(i.data());
        }
        (Some(i), kept) => *kept = Some(i.data().to_vec()),
        (None, kept) => *kept = None,
    }
    out.frame = if ground.is_some() {
        CloudFrame::Ground
    } else {
        CloudFrame::CameraOptical
    };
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

/// The ground-frame cloud of a disparity map for a camera `pose` (the one-pass
/// [`disparity_to_points_in_ground`]).
pub fn disparity_to_points_ground(
    disparity: &Image<f32>,
    geometry: &RectifiedGeometry,
    pose: &GroundPose,
    intensity: Option<&GrayImage>,
) -> Result<PointCloud, StereoError> {
    let t = GroundFromCamera::from_pose(pose)?;
    disparity_to_points_in_ground(disparity, geometry, intensity, &t)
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

    /// The one-pass ground cloud equals the camera cloud moved by the transform (f32
    /// arithmetic: within a micrometre at these ranges).
    #[test]
    fn one_pass_ground_cloud_equals_camera_cloud_moved() {
        let g = geometry();
        let d = Image::from_fn(g.width, g.height, |x, y| {
            if (x + y) % 7 == 0 {
                f32::INFINITY
            } else {
                4.0 + (x % 13) as f32 * 0.5
            }
        });
        let t = GroundFromCamera::from_height_tilt(1.44, 15.0).unwrap();
        let cam = disparity_to_points_camera(&d, &g, None).unwrap();
        let moved = ground_cloud_from_camera(&cam, &t);
        let fused = disparity_to_points_in_ground(&d, &g, None, &t).unwrap();
        assert_eq!(fused.frame, CloudFrame::Ground);
        for (a, b) in moved.points.iter().zip(&fused.points) {
            for k in 0..3 {
                assert!(
                    a[k].is_nan() == b[k].is_nan()
                        && (a[k].is_nan() || (a[k] - b[k]).abs() < 1e-5 * a[k].abs().max(1.0)),
                    "{a:?} vs {b:?}"
                );
            }
        }
    }

    /// The range limit drops the far tail (small disparities) and keeps the rest.
    #[test]
    fn a_range_limit_drops_the_far_tail() {
        let g = geometry(); // f b = 10 m px
        let d = Image::from_fn(g.width, g.height, |x, _| if x < 2 { 1.0 } else { 5.0 });
        let all = disparity_to_points(&d, &g, None, None, f64::INFINITY).unwrap();
        assert_eq!(all.valid_count(), g.width * g.height);
        // z = 10 m at 1 px, 2 m at 5 px: a 5 m limit keeps only the 5-px points
        let near = disparity_to_points(&d, &g, None, None, 5.0).unwrap();
        assert_eq!(near.valid_count(), (g.width - 2) * g.height);
        assert!(near.valid().all(|(p, _)| p[2] <= 5.0));
        assert!(disparity_to_points(&d, &g, None, None, 0.0).is_err());
        assert!(disparity_to_points(&d, &g, None, None, f64::NAN).is_err());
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
