//! Sub-pixel corner refinement in the manner of OpenCV's `cornerSubPix`: at the true
//! corner q every image gradient g_p in the window is orthogonal to p − q, so
//! q = (Σ w GᵀG)⁻¹ Σ w GᵀG p over the window (Gaussian weights as OpenCV's mask),
//! iterated on bilinearly resampled windows until the step is below `epsilon_px`.

use crate::fimage::FloatImage;

/// Refinement settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubpixParams {
    /// Half side of the search window: the window is `2 h + 1` px square
    /// (11, the default, is `winSize = Size(11, 11)` of OpenCV's calibration samples, a 23x23 window).
    pub half_window: usize,
    pub max_iterations: usize,
    /// Stop when a step moves the corner less than this, px.
    pub epsilon_px: f64,
}

impl Default for SubpixParams {
    fn default() -> Self {
        Self {
            half_window: 11,
            max_iterations: 40,
            epsilon_px: 1e-3,
        }
    }
}

/// Refines every point in place (a point that would leave its window keeps its start,
/// as OpenCV).
pub fn refine_corners(img: &FloatImage, points: &mut [[f64; 2]], params: &SubpixParams) {
    let hw = params.half_window.max(1) as isize;
    let win = (2 * hw + 1) as usize;
    let mut mask = vec![0.0f64; win * win];
    for i in 0..win {
        let y = (i as f64 - hw as f64) / hw as f64;
        for j in 0..win {
            let x = (j as f64 - hw as f64) / hw as f64;
            mask[i * win + j] = (-y * y).exp() * (-x * x).exp();
        }
    }
    let side = win + 2;
    let mut patch = vec![0.0f64; side * side];
    let eps2 = params.epsilon_px * params.epsilon_px;
    for p in points.iter_mut() {
        let start = *p;
        let mut c = start;
        for _ in 0..params.max_iterations {
            // patch pixel (x, y) samples c + (x − hw − 1, y − hw − 1)
            for y in 0..side {
                for x in 0..side {
                    patch[y * side + x] = f64::from(img.sample(
                        c[0] + x as f64 - hw as f64 - 1.0,
                        c[1] + y as f64 - hw as f64 - 1.0,
                    ));
                }
            }
            let (mut a, mut b, mut cc, mut bb1, mut bb2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..win {
                for j in 0..win {
                    let m = mask[i * win + j];
                    let at = |dx: isize, dy: isize| {
                        patch[((i as isize + 1 + dy) as usize) * side
                            + (j as isize + 1 + dx) as usize]
                    };
                    let gx = at(1, 0) - at(-1, 0);
                    let gy = at(0, 1) - at(0, -1);
                    let (gxx, gxy, gyy) = (gx * gx * m, gx * gy * m, gy * gy * m);
                    let px = j as f64 - hw as f64;
                    let py = i as f64 - hw as f64;
                    a += gxx;
                    b += gxy;
                    cc += gyy;
                    bb1 += gxx * px + gxy * py;
                    bb2 += gxy * px + gyy * py;
                }
            }
            let det = a * cc - b * b;
            if det.abs() <= f64::EPSILON * f64::EPSILON {
                break;
            }
            let s = 1.0 / det;
            let next = [
                c[0] + cc * s * bb1 - b * s * bb2,
                c[1] - b * s * bb1 + a * s * bb2,
            ];
            let moved = (next[0] - c[0]).powi(2) + (next[1] - c[1]).powi(2);
            c = next;
            if c[0] < 0.0
                || c[1] < 0.0
                || c[0] >= img.width as f64
                || c[1] >= img.height as f64
                || moved <= eps2
            {
                break;
            }
        }
        if !c[0].is_finite()
            || !c[1].is_finite()
            || (c[0] - start[0]).abs() > hw as f64
            || (c[1] - start[1]).abs() > hw as f64
        {
            c = start;
        }
        *p = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An X-junction at `(x0, y0)` rotated by `angle`, each pixel the exact area share
    /// (16x16 sub-samples) of the dark quadrants, blurred by a lens of sigma 1 px. (On a
    /// perfectly sharp corner the squared-gradient weighting of this method — OpenCV's
    /// too — is biased by up to ~0.1 px: the central differences of an area-sampled step
    /// are not symmetric about it.)
    fn x_corner(x0: f64, y0: f64, angle: f64) -> FloatImage {
        let (w, h) = (41, 41);
        let (c, s) = (angle.cos(), angle.sin());
        let mut data = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut dark = 0;
                for sy in 0..16 {
                    for sx in 0..16 {
                        let u = x as f64 - 0.5 + (sx as f64 + 0.5) / 16.0 - x0;
                        let v = y as f64 - 0.5 + (sy as f64 + 0.5) / 16.0 - y0;
                        let (a, b) = (c * u + s * v, -s * u + c * v);
                        if (a > 0.0) == (b > 0.0) {
                            dark += 1;
                        }
                    }
                }
                data[y * w + x] = 220.0 - 190.0 * dark as f32 / 256.0;
            }
        }
        FloatImage {
            width: w,
            height: h,
            data,
        }
        .blurred(1.0)
    }

    #[test]
    fn a_blurred_corner_is_found_as_opencv_finds_it() {
        // cv2.cornerSubPix(winSize (5, 5)) on the same render (cv2.GaussianBlur sigma 1),
        // started at (21, 19): (20.343369, 19.779541), (20.340696, 19.782576) with (11, 11)
        for (half_window, want) in [(5, [20.343369, 19.779541]), (11, [20.340696, 19.782576])] {
            let img = x_corner(20.3, 19.8, 0.0);
            let mut p = [[21.0, 19.0]];
            let params = SubpixParams {
                half_window,
                ..SubpixParams::default()
            };
            refine_corners(&img, &mut p, &params);
            let d = (p[0][0] - want[0]).hypot(p[0][1] - want[1]);
            assert!(
                d < 2e-3,
                "window {half_window}: {p:?} against OpenCV's {want:?}"
            );
        }
        // and within 0.06 px of the truth at other positions and angles
        for &(x0, y0, angle) in &[(19.6, 20.45, 0.4), (20.9, 20.1, -0.7)] {
            let img = x_corner(x0, y0, angle);
            let mut p = [[x0.round() + 1.0, y0.round() - 1.0]];
            refine_corners(&img, &mut p, &SubpixParams::default());
            let e = (p[0][0] - x0).hypot(p[0][1] - y0);
            assert!(e < 0.06, "({x0}, {y0}) at {angle} rad: {p:?}, error {e}");
        }
    }

    #[test]
    fn a_flat_window_leaves_the_point_where_it_was() {
        let img = FloatImage {
            width: 30,
            height: 30,
            data: vec![100.0; 900],
        };
        let mut p = [[15.2, 14.7]];
        refine_corners(&img, &mut p, &SubpixParams::default());
        assert_eq!(p, [[15.2, 14.7]]);
    }
}
