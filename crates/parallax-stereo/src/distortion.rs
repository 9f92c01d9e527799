//! Lens models on normalised image coordinates `(x, y) = (X/Z, Y/Z)`: plumb_bob,
//! rational_polynomial (with thin prism terms) and equidistant (fisheye), forward
//! ([`distort`]) and inverse ([`undistort`], fixed-point iteration as OpenCV).

use crate::calib::{Distortion, DistortionModel};

/// Iterations OpenCV's `undistortPoints` uses by default (`stereoRectify` relies on it):
/// keep it to reproduce OpenCV's rectified principal points.
pub const OPENCV_UNDISTORT_ITERATIONS: usize = 5;
/// Iterations for an accurate inverse (fisheye Newton steps, or pinhole when precision matters).
pub const PRECISE_UNDISTORT_ITERATIONS: usize = 20;

/// Maps an ideal normalised point to its distorted normalised position.
pub fn distort(d: &Distortion, x: f64, y: f64) -> (f64, f64) {
    let k = |i| d.coeff(i);
    match d.model {
        DistortionModel::None => (x, y),
        DistortionModel::PlumbBob | DistortionModel::RationalPolynomial => {
            let r2 = x * x + y * y;
            let r4 = r2 * r2;
            let r6 = r4 * r2;
            let num = 1.0 + k(0) * r2 + k(1) * r4 + k(4) * r6;
            let den = 1.0 + k(5) * r2 + k(6) * r4 + k(7) * r6;
            let radial = num / den;
            let (p1, p2) = (k(2), k(3));
            let xd =
                x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) + k(8) * r2 + k(9) * r4;
            let yd =
                y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y + k(10) * r2 + k(11) * r4;
            (xd, yd)
        }
        DistortionModel::Equidistant => {
            let r = (x * x + y * y).sqrt();
            if r < f64::EPSILON {
                return (x, y);
            }
            let theta = r.atan();
            let t2 = theta * theta;
            let theta_d = theta * (1.0 + t2 * (k(0) + t2 * (k(1) + t2 * (k(2) + t2 * k(3)))));
            let s = theta_d / r;
            (x * s, y * s)
        }
    }
}

/// Inverts [`distort`]: for pinhole models OpenCV's fixed-point iteration (`iterations`
/// steps; use [`OPENCV_UNDISTORT_ITERATIONS`] to match OpenCV), for fisheye Newton's
/// method on theta. Returns `None` when the iteration leaves the model's valid domain.
pub fn undistort(d: &Distortion, xd: f64, yd: f64, iterations: usize) -> Option<(f64, f64)> {
    let k = |i| d.coeff(i);
    match d.model {
        DistortionModel::None => Some((xd, yd)),
        DistortionModel::PlumbBob | DistortionModel::RationalPolynomial => {
            let (mut x, mut y) = (xd, yd);
            for _ in 0..iterations {
                let r2 = x * x + y * y;
                let icdist = (1.0 + ((k(7) * r2 + k(6)) * r2 + k(5)) * r2)
                    / (1.0 + ((k(4) * r2 + k(1)) * r2 + k(0)) * r2);
                if icdist < 0.0 {
                    return Some((xd, yd));
                }
                let dx =
                    2.0 * k(2) * x * y + k(3) * (r2 + 2.0 * x * x) + k(8) * r2 + k(9) * r2 * r2;
                let dy =
                    k(2) * (r2 + 2.0 * y * y) + 2.0 * k(3) * x * y + k(10) * r2 + k(11) * r2 * r2;
                x = (xd - dx) * icdist;
                y = (yd - dy) * icdist;
            }
            Some((x, y))
        }
        DistortionModel::Equidistant => {
            let theta_d = (xd * xd + yd * yd).sqrt();
            if theta_d < f64::EPSILON {
                return Some((xd, yd));
            }
            let theta_d = theta_d.min(std::f64::consts::FRAC_PI_2);
            let mut theta = theta_d;
            for _ in 0..iterations.max(PRECISE_UNDISTORT_ITERATIONS) {
                let t2 = theta * theta;
                let f =
                    theta * (1.0 + t2 * (k(0) + t2 * (k(1) + t2 * (k(2) + t2 * k(3))))) - theta_d;
                let df = 1.0
                    + t2 * (3.0 * k(0) + t2 * (5.0 * k(1) + t2 * (7.0 * k(2) + 9.0 * t2 * k(3))));
                if df.abs() < f64::EPSILON {
                    return None;
                }
                theta -= f / df;
            }
            if !(0.0..std::f64::consts::FRAC_PI_2).contains(&theta) {
                return None;
            }
            let s = theta.tan() / theta_d;
            Some((xd * s, yd * s))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn models() -> Vec<Distortion> {
        vec![
            Distortion {
                model: DistortionModel::PlumbBob,
                coeffs: vec![-0.27, 0.058, -0.0006, -0.0008, 0.0],
            },
            Distortion {
                model: DistortionModel::RationalPolynomial,
                coeffs: vec![-0.26, -0.05, 0.0018, -0.0003, 0.0, 0.0, 0.0, -0.29],
            },
            Distortion {
                model: DistortionModel::Equidistant,
                coeffs: vec![0.05, -0.01, 0.002, -0.0005],
            },
        ]
    }

    #[test]
    fn undistort_inverts_distort_inside_the_image() {
        for d in models() {
            for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.6, 0.4), (0.8, 0.5)] {
                let (xd, yd) = distort(&d, x, y);
                let (ux, uy) = undistort(&d, xd, yd, 200).unwrap();
                assert!(
                    (ux - x).abs() < 1e-6 && (uy - y).abs() < 1e-6,
                    "{:?} {x},{y} -> {ux},{uy}",
                    d.model
                );
            }
        }
    }

    #[test]
    fn barrel_distortion_pulls_points_inward() {
        let d = &models()[0];
        let (xd, _) = distort(d, 0.8, 0.0);
        assert!(xd < 0.8 && xd > 0.6, "{xd}");
    }
}
