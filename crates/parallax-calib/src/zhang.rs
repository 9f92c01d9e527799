//! The closed-form start: a homography per view (normalised DLT), the focal lengths from
//! their orthogonality constraints with the principal point at the image centre and no
//! distortion (OpenCV's `initIntrinsicParams2D`, Zhang's method with the centre fixed),
//! and each view's pose from its homography.

use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};

use crate::error::CalibrateError;

/// Homography `H` with `[u v 1]ᵀ ~ H [X Y 1]ᵀ` from planar object points (z = 0).
pub fn homography(object: &[[f64; 3]], image: &[[f64; 2]]) -> Result<Matrix3<f64>, CalibrateError> {
    let n = object.len();
    if n < 4 || image.len() != n {
        return Err(CalibrateError::Solve(
            "a homography needs 4 or more points".into(),
        ));
    }
    let norm = |pts: &mut dyn Iterator<Item = [f64; 2]>| -> Matrix3<f64> {
        let v: Vec<[f64; 2]> = pts.collect();
        let m = v.len() as f64;
        let (mx, my) = v
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p[0] / m, b + p[1] / m));
        let d = v
            .iter()
            .map(|p| ((p[0] - mx).powi(2) + (p[1] - my).powi(2)).sqrt())
            .sum::<f64>()
            / m;
        let s = if d > 0.0 {
            std::f64::consts::SQRT_2 / d
        } else {
            1.0
        };
        Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
    };
    let to = norm(&mut object.iter().map(|p| [p[0], p[1]]));
    let ti = norm(&mut image.iter().copied());
    let mut a = DMatrix::<f64>::zeros(2 * n, 9);
    for (k, (o, i)) in object.iter().zip(image).enumerate() {
        let p = to * Vector3::new(o[0], o[1], 1.0);
        let q = ti * Vector3::new(i[0], i[1], 1.0);
        let (x, y, u, v) = (p.x / p.z, p.y / p.z, q.x / q.z, q.y / q.z);
        let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u];
        let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v];
        for c in 0..9 {
            a[(2 * k, c)] = r0[c];
            a[(2 * k + 1, c)] = r1[c];
        }
    }
    // the null vector of A: the eigenvector of AᵀA with the smallest eigenvalue
    let ata = a.transpose() * &a;
    let eig = ata.symmetric_eigen();
    let (imin, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| CalibrateError::Solve("empty homography system".into()))?;
    let h = eig.eigenvectors.column(imin);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let ti_inv = ti
        .try_inverse()
        .ok_or_else(|| CalibrateError::Solve("degenerate image points".into()))?;
    let hm = ti_inv * hn * to;
    if hm[(2, 2)].abs() < 1e-300 || !hm.iter().all(|v| v.is_finite()) {
        return Err(CalibrateError::Solve("degenerate homography".into()));
    }
    Ok(hm / hm[(2, 2)])
}

/// Focal lengths from the homographies with the principal point at `(cx, cy)`.
pub fn focal_from_homographies(
    hs: &[Matrix3<f64>],
    cx: f64,
    cy: f64,
) -> Result<(f64, f64), CalibrateError> {
    let shift = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    let mut a = DMatrix::<f64>::zeros(2 * hs.len(), 2);
    let mut b = nalgebra::DVector::<f64>::zeros(2 * hs.len());
    for (i, h) in hs.iter().enumerate() {
        let h = shift * h;
        let (mut hh, mut vv, mut d1, mut d2) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        let mut n = [0.0; 4];
        for j in 0..3 {
            let (t0, t1) = (h[(j, 0)], h[(j, 1)]);
            hh[j] = t0;
            vv[j] = t1;
            d1[j] = (t0 + t1) * 0.5;
            d2[j] = (t0 - t1) * 0.5;
            n[0] += t0 * t0;
            n[1] += t1 * t1;
            n[2] += d1[j] * d1[j];
            n[3] += d2[j] * d2[j];
        }
        let n: Vec<f64> = n.iter().map(|v| 1.0 / v.sqrt()).collect();
        for j in 0..3 {
            hh[j] *= n[0];
            vv[j] *= n[1];
            d1[j] *= n[2];
            d2[j] *= n[3];
        }
        a[(2 * i, 0)] = hh[0] * vv[0];
        a[(2 * i, 1)] = hh[1] * vv[1];
        b[2 * i] = -hh[2] * vv[2];
        a[(2 * i + 1, 0)] = d1[0] * d2[0];
        a[(2 * i + 1, 1)] = d1[1] * d2[1];
        b[2 * i + 1] = -d1[2] * d2[2];
    }
    let f = a
        .svd(true, true)
        .solve(&b, 1e-15)
        .map_err(|e| CalibrateError::Solve(format!("focal length system: {e}")))?;
    let fx = (1.0 / f[0].abs()).sqrt();
    let fy = (1.0 / f[1].abs()).sqrt();
    if !(fx.is_finite() && fy.is_finite() && fx > 0.0 && fy > 0.0) {
        return Err(CalibrateError::Solve(
            "the views do not determine a focal length (are the boards all fronto-parallel?)"
                .into(),
        ));
    }
    Ok((fx, fy))
}

/// The board pose `(rotation vector, translation)` of a view from its homography.
pub fn pose_from_homography(
    k: &Matrix3<f64>,
    h: &Matrix3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let ki = k.try_inverse()?;
    let m = ki * h;
    let (c1, c2, c3) = (
        m.column(0).into_owned(),
        m.column(1).into_owned(),
        m.column(2).into_owned(),
    );
    let mut lambda = 2.0 / (c1.norm() + c2.norm());
    if (c3 * lambda).z < 0.0 {
        lambda = -lambda;
    }
    let r1 = c1 * lambda;
    let r2 = c2 * lambda;
    let r3 = r1.cross(&r2);
    let q = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = q.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        r = -r;
    }
    let rot = Rotation3::from_matrix_unchecked(r);
    Some((rot.scaled_axis(), c3 * lambda))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_views_give_the_exact_focal_length_and_pose() {
        let k = Matrix3::new(600.0, 0.0, 319.5, 0.0, 590.0, 239.5, 0.0, 0.0, 1.0);
        let object = crate::board::object_points(9, 6, 0.03);
        let mut hs = Vec::new();
        let mut poses = Vec::new();
        for (i, (ax, ay)) in [(0.3, 0.1), (-0.2, 0.35), (0.1, -0.4)].iter().enumerate() {
            let r = Rotation3::from_euler_angles(*ax, *ay, 0.1 * i as f64);
            let t = Vector3::new(-0.1, -0.05, 0.6 + 0.1 * i as f64);
            let image: Vec<[f64; 2]> = object
                .iter()
                .map(|o| {
                    let p = k * (r * Vector3::new(o[0], o[1], o[2]) + t);
                    [p.x / p.z, p.y / p.z]
                })
                .collect();
            hs.push(homography(&object, &image).unwrap());
            poses.push((r.scaled_axis(), t));
        }
        let (fx, fy) = focal_from_homographies(&hs, 319.5, 239.5).unwrap();
        assert!(
            (fx - 600.0).abs() < 1e-6 && (fy - 590.0).abs() < 1e-6,
            "{fx} {fy}"
        );
        for (h, (rvec, t)) in hs.iter().zip(&poses) {
            let (r2, t2) = pose_from_homography(&k, h).unwrap();
            assert!((r2 - rvec).norm() < 1e-8 && (t2 - t).norm() < 1e-8);
        }
        assert!(homography(&object[..3], &[[0.0, 0.0]; 3]).is_err());
    }
}
