//! Height uncertainty of stereo points from the first-order stereo error model.
//!
//! Depth Z = f·b/d (f focal length in px, b baseline in m, d disparity in px), so a
//! disparity error σ_d (px) gives the depth error σ_Z = Z²·σ_d/(f·b) (m; SPEC).
//!
//! The error moves a point **along its own viewing ray**: the pixel fixes the normalised
//! image coordinates, P = Z·(x_n, y_n, 1), so δP = (δZ/Z)·P. In the ground frame the ray
//! from the camera centre C = (0, 0, H) to the point p has vertical component p_z − H,
//! so the height error is
//!
//! ```text
//! σ_h = σ_Z · (H − p_z) / Z  =  Z · (H − p_z) · σ_d / (f · b)      [m]
//! ```
//!
//! the range error σ_range = σ_Z·|p − C|/Z times the ray's vertical direction cosine
//! (H − p_z)/|p − C|. On flat ground at distance y this is σ_Z·H/√(y² + H²) with Z read as
//! the slant range (SPEC's approximation): far smaller than σ_Z, because grazing rays are
//! nearly horizontal.

use parallax_geometry::GroundFromCamera;

use crate::TerrainError;

/// Default σ_d, px: the sub-pixel noise of Parallax's default matcher (SGM, window 9),
/// measured on rendered rock fields against their exact disparity (`disp0GT.pfm`;
/// robust σ = 1.4826·MAD over every pixel valid in both): 0.198-0.215 px on eight
/// 640x480 Hyperion fields (camera 1.44 m, tilt 15°, seeds 11-18) at the renderer's
/// default sensor noise σ 1.5 grey levels (0.54-0.58 px at σ 6, 0.94-0.97 px at σ 12:
/// a noisier sensor is caught by the mapper's per-frame noise scale, or pass
/// `--disparity-sigma-px`). See the terrain README, *Robust defaults*.
pub const DEFAULT_DISPARITY_SIGMA_PX: f64 = 0.21;

/// The stereo rig's error model: focal length, baseline and disparity noise.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StereoErrorModel {
    /// Focal length of the rectified pair, px.
    pub focal_px: f64,
    /// Baseline, m.
    pub baseline_m: f64,
    /// Standard deviation of the disparity, px (the matcher's sub-pixel noise).
    pub disparity_sigma_px: f64,
}

impl StereoErrorModel {
    /// Errors unless focal length and baseline are finite and > 0 and σ_d finite and ≥ 0.
    pub fn validate(&self) -> Result<(), TerrainError> {
        let check = |name, value: f64, ok: bool, expected| {
            if ok {
                Ok(())
            } else {
                Err(TerrainError::InvalidParam {
                    name,
                    value,
                    expected,
                })
            }
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        check(
            "focal_px",
            self.focal_px,
            positive(self.focal_px),
            "a finite value > 0",
        )?;
        check(
            "baseline_m",
            self.baseline_m,
            positive(self.baseline_m),
            "a finite value > 0",
        )?;
        let s = self.disparity_sigma_px;
        check(
            "disparity_sigma_px",
            s,
            s.is_finite() && s >= 0.0,
            "a finite value >= 0",
        )
    }

    /// σ_Z = Z²·σ_d/(f·b), m, at depth `depth_m` along the optical axis.
    pub fn depth_sigma_m(&self, depth_m: f64) -> f64 {
        depth_m * depth_m * self.disparity_sigma_px / (self.focal_px * self.baseline_m)
    }
}

/// Per-point height noise of one camera over the ground: [`StereoErrorModel`] with the
/// camera's pose, evaluated on ground-frame points (see the module docs for the formula).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoHeightNoise {
    /// The optical axis in ground coordinates (unit).
    axis: [f32; 3],
    camera_height_m: f32,
    /// σ_d / (f·b), 1/m.
    scale_per_m: f32,
    /// Focal length, px, and the matcher's support window, px (0: none).
    focal_px: f32,
    support_window_px: f32,
}

impl StereoHeightNoise {
    /// The noise of `model` for a camera placed by `ground_from_camera`.
    pub fn new(
        model: &StereoErrorModel,
        ground_from_camera: &GroundFromCamera,
    ) -> Result<Self, TerrainError> {
        model.validate()?;
        // The camera z axis in ground coordinates is column 2 of R (ground ← camera).
        let r = ground_from_camera.rotation();
        Ok(Self {
            axis: [r[0][2], r[1][2], r[2][2]].map(|v| v as f32),
            camera_height_m: ground_from_camera.camera_height_m() as f32,
            scale_per_m: (model.disparity_sigma_px / (model.focal_px * model.baseline_m)) as f32,
            focal_px: model.focal_px as f32,
            support_window_px: 0.0,
        })
    }

    /// The same noise with the matcher's support window (side, px): a window-based
    /// matcher gives each pixel the disparity of whatever dominates its window, so a
    /// point may belong anywhere within the window's footprint (at a depth edge, the
    /// nearer surface's disparity spreads over the farther one's pixels). Only the
    /// position margin uses it (see [`Self::support_position_sigma_m`]); non-finite or
    /// negative sides count as 0.
    pub fn with_support_window(mut self, window_px: f64) -> Self {
        self.support_window_px = if window_px.is_finite() && window_px > 0.0 {
            window_px as f32
        } else {
            0.0
        };
        self
    }

    /// σ of a point's horizontal position from the support window, m, at horizontal
    /// distance `d_m` from the camera's foot and `lever_m` = H − z below the camera:
    /// the window's side w as a uniform spread (σ = w/√12 px), times the ground length
    /// of one pixel row there, ρ²/(f·(H − z)) (ρ the slant range). 0 without a window.
    pub fn support_position_sigma_m(&self, d_m: f32, lever_m: f32) -> f32 {
        if self.support_window_px <= 0.0 || lever_m <= 0.0 {
            return 0.0;
        }
        let rho2 = d_m * d_m + lever_m * lever_m;
        self.support_window_px / 12f32.sqrt() * rho2 / (self.focal_px * lever_m)
    }

    /// The ground length of `rows` image rows, m, at horizontal distance `d_m` from the
    /// camera's foot and `lever_m` = H − z below the camera: rows·ρ²/(f·(H − z)) (ρ the
    /// slant range; one row subtends 1/f rad, and a ray at depression H/ρ meets level
    /// ground over ρ²/(H − z) per radian). 0 when `lever_m` ≤ 0.
    pub fn ground_length_of_rows_m(&self, rows: f32, d_m: f32, lever_m: f32) -> f32 {
        if lever_m <= 0.0 || rows.is_nan() || rows <= 0.0 {
            return 0.0;
        }
        rows * (d_m * d_m + lever_m * lever_m) / (self.focal_px * lever_m)
    }

    /// The camera's height above the ground origin, m.
    pub fn camera_height_m(&self) -> f32 {
        self.camera_height_m
    }

    /// σ_h = Z·(H − z)·σ_d/(f·b), m, of ground point `p` (Z its depth along the axis).
    #[inline]
    pub fn height_sigma_m(&self, p: [f32; 3]) -> f32 {
        let dz = p[2] - self.camera_height_m;
        let depth_m = self.axis[0] * p[0] + self.axis[1] * p[1] + self.axis[2] * dz;
        (depth_m * dz * self.scale_per_m).abs()
    }

    /// σ_h², m².
    #[inline]
    pub fn height_variance_m2(&self, p: [f32; 3]) -> f32 {
        let s = self.height_sigma_m(p);
        s * s
    }

    /// Pixels per m² the camera sees of level ground at ground point `p` (its height
    /// p_z taken as the ground's): f²·(H − p_z)/Z³, Z the depth of `p` along the optical
    /// axis (a pixel's solid angle is cos³φ/f², a level patch at range R subtends
    /// (H − p_z)/R of its area over R²). 0 at or above the camera, or behind it.
    #[inline]
    pub fn ground_pixels_per_m2(&self, p: [f32; 3]) -> f32 {
        let dz = p[2] - self.camera_height_m;
        let depth_m = self.axis[0] * p[0] + self.axis[1] * p[1] + self.axis[2] * dz;
        if !(depth_m > 0.0 && dz < 0.0) {
            return 0.0;
        }
        self.focal_px * self.focal_px * -dz / (depth_m * depth_m * depth_m)
    }

    /// σ_h² of every point into `out` (cleared first; NaN for non-finite points).
    pub fn height_variances_m2(&self, points: &[[f32; 3]], out: &mut Vec<f32>) {
        out.clear();
        out.extend(points.iter().map(|&p| self.height_variance_m2(p)));
    }
}

/// The height variance of each point a frame adds to a
/// [`FusedTerrainMap`](crate::FusedTerrainMap).
#[derive(Clone, Copy, Debug)]
pub enum HeightVariance<'a> {
    /// Every point the same, m².
    Constant(f32),
    /// One per point, m², in the order of the points (lengths must match).
    PerPoint(&'a [f32]),
    /// From the stereo error model, evaluated on each point of the frame.
    Stereo(&'a StereoHeightNoise),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_camera_height_error_follows_the_ray_cosine() {
        let model = StereoErrorModel {
            focal_px: 500.0,
            baseline_m: 0.2,
            disparity_sigma_px: 0.25,
        };
        let t = GroundFromCamera::from_height_tilt(1.5, 0.0).unwrap();
        let noise = StereoHeightNoise::new(&model, &t).unwrap();
        // A ground point 6 m ahead: Z = 6, σ_Z = 36·0.25/100 = 0.09 m, σ_h = σ_Z·1.5/6.
        let s = noise.height_sigma_m([0.0, 6.0, 0.0]);
        assert!((model.depth_sigma_m(6.0) - 0.09).abs() < 1e-12);
        assert!((s - 0.0225).abs() < 1e-6, "{s}");
        // A point at camera height has a horizontal ray: no height error.
        assert_eq!(noise.height_sigma_m([1.0, 6.0, 1.5]), 0.0);
        // Looking straight down the ray is vertical: σ_h = σ_Z.
        let down = GroundFromCamera::from_height_tilt(1.5, 90.0).unwrap();
        let noise = StereoHeightNoise::new(&model, &down).unwrap();
        let s = noise.height_sigma_m([0.0, 0.0, 0.0]);
        assert!(
            (f64::from(s) - model.depth_sigma_m(1.5)).abs() < 1e-7,
            "{s}"
        );
        let bad = StereoErrorModel {
            baseline_m: 0.0,
            ..model
        };
        assert!(StereoHeightNoise::new(&bad, &t).is_err());
    }

    #[test]
    fn the_support_window_spreads_a_point_over_its_footprint_on_the_ground() {
        let model = StereoErrorModel {
            focal_px: 500.0,
            baseline_m: 0.2,
            disparity_sigma_px: 0.25,
        };
        let t = GroundFromCamera::from_height_tilt(1.5, 15.0).unwrap();
        let plain = StereoHeightNoise::new(&model, &t).unwrap();
        assert_eq!(plain.support_position_sigma_m(6.0, 1.5), 0.0);
        let windowed = plain.with_support_window(9.0);
        // One pixel row at 6 m on the ground: ρ²/(f·H) = (36 + 2.25)/(500·1.5) m; a
        // 9 px window as a uniform spread has σ = 9/√12 px.
        let expect = 9.0 / 12f32.sqrt() * 38.25 / 750.0;
        assert!((windowed.support_position_sigma_m(6.0, 1.5) - expect).abs() < 1e-6);
        // Farther is coarser (∝ ρ²), and nothing at or above the camera.
        assert!(windowed.support_position_sigma_m(8.0, 1.5) > 1.7 * expect);
        assert_eq!(windowed.support_position_sigma_m(6.0, 0.0), 0.0);
        assert_eq!(
            windowed.height_sigma_m([0.0, 6.0, 0.0]),
            plain.height_sigma_m([0.0, 6.0, 0.0])
        );
        assert_eq!(plain.with_support_window(f64::NAN), plain);
    }
}
