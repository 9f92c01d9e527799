//! Depth images from disparity: Z = f·b / (d + doffs) per pixel, metres, non-finite where
//! the disparity has no value (ROS `32FC1` depth; `parallax_image::write_depth_png16_mm`
//! writes the `16UC1` millimetre form).

use parallax_image::Image;

use crate::calib::RectifiedGeometry;

/// The depth of every pixel of `disparity` (px) under `geometry`, m; `f32::INFINITY` where
/// the disparity is invalid or gives no positive depth.
pub fn depth_from_disparity(disparity: &Image<f32>, geometry: &RectifiedGeometry) -> Image<f32> {
    let mut depth = Image::new(disparity.width(), disparity.height(), f32::INFINITY);
    for y in 0..disparity.height() {
        for x in 0..disparity.width() {
            if let Some(z) = geometry.depth_m(f64::from(disparity.get(x, y))) {
                depth.set(x, y, z as f32);
            }
        }
    }
    depth
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_is_focal_times_baseline_over_disparity_and_invalid_stays_invalid() {
        let g = RectifiedGeometry {
            width: 2,
            height: 1,
            f_px: 500.0,
            fy_px: 500.0,
            cx_px: 1.0,
            cy_px: 0.5,
            doffs_px: 0.0,
            baseline_m: 0.2,
        };
        let mut d = Image::new(2, 1, f32::INFINITY);
        d.set(0, 0, 10.0);
        let z = depth_from_disparity(&d, &g);
        assert!((z.get(0, 0) - 10.0).abs() < 1e-6);
        assert!(!z.get(1, 0).is_finite());
    }
}
