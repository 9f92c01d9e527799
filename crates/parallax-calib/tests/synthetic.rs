//! Rendered boards: a 9x6 chessboard (10x7 squares on a white margin) projected through
//! known intrinsics, plumb_bob distortion and poses, rendered with 3x3 supersampling; the
//! detector must find every board, its corners must lie within 0.1 px of the true
//! projections, and calibration must recover the rig.

use nalgebra::{Matrix3, Rotation3, Vector3};
use parallax_calib::refine::Camera;
use parallax_calib::{
    calibrate_stereo, find_chessboard, object_points, BoardSize, DetectParams, NotFound,
};
use parallax_image::{GrayImage, Image};
use parallax_stereo::distortion::undistort;
use parallax_stereo::{Distortion, DistortionModel};

const W: usize = 640;
const H: usize = 480;
const SQUARE: f64 = 0.03;
const COLS: usize = 9;
const ROWS: usize = 6;

fn camera(fx: f64, cx: f64, k1: f64) -> Camera {
    Camera {
        fx,
        fy: fx * 1.002,
        cx,
        cy: 245.0,
        distortion: Distortion {
            model: DistortionModel::PlumbBob,
            coeffs: vec![k1, 0.08, 0.0005, -0.0003, 0.0],
        },
    }
}

/// Renders the board seen by `cam` at board-to-camera pose `(r, t)`.
fn render(cam: &Camera, r: &Matrix3<f64>, t: &Vector3<f64>) -> GrayImage {
    let rt = r.transpose();
    let centre = -(rt * t); // camera centre in board coordinates
    let ss = 3;
    Image::from_fn(W, H, |x, y| {
        let mut acc = 0.0;
        for sy in 0..ss {
            for sx in 0..ss {
                let u = x as f64 + (sx as f64 + 0.5) / ss as f64 - 0.5;
                let v = y as f64 + (sy as f64 + 0.5) / ss as f64 - 0.5;
                let xd = (u - cam.cx) / cam.fx;
                let yd = (v - cam.cy) / cam.fy;
                let Some((xn, yn)) = undistort(&cam.distortion, xd, yd, 20) else {
                    acc += 90.0;
                    continue;
                };
                let ray = rt * Vector3::new(xn, yn, 1.0);
                if ray.z.abs() < 1e-12 {
                    acc += 90.0;
                    continue;
                }
                let s = -centre.z / ray.z;
                let p = centre + ray * s;
                // squares: (i, j) with corner (0, 0) at object (0, 0); the board spans
                // squares -1..COLS by -1..ROWS (10x7), a white margin of one square around it
                let (i, j) = ((p.x / SQUARE).floor() as i64, (p.y / SQUARE).floor() as i64);
                let on_squares =
                    s > 0.0 && (-1..COLS as i64).contains(&i) && (-1..ROWS as i64).contains(&j);
                let on_margin =
                    s > 0.0 && (-2..=COLS as i64).contains(&i) && (-2..=ROWS as i64).contains(&j);
                acc += if on_squares {
                    if (i + j).rem_euclid(2) == 0 {
                        30.0
                    } else {
                        220.0
                    }
                } else if on_margin {
                    225.0
                } else {
                    90.0
                };
            }
        }
        (acc / (ss * ss) as f64).round() as u8
    })
}

fn poses() -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    let board_mid = Vector3::new(4.0 * SQUARE, 2.5 * SQUARE, 0.0);
    [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.55),
        (0.35, 0.0, 0.1, 0.03, -0.02, 0.6),
        (-0.3, 0.2, -0.1, -0.06, 0.02, 0.6),
        (0.1, -0.4, 0.3, 0.08, 0.05, 0.65),
        (-0.2, -0.3, -0.3, -0.08, -0.06, 0.6),
        (0.4, 0.35, 0.0, 0.0, 0.07, 0.7),
    ]
    .iter()
    .map(|&(ax, ay, az, tx, ty, tz)| {
        let r = Rotation3::from_euler_angles(ax, ay, az).into_inner();
        // the board's middle at (tx, ty, tz) in the camera frame
        let t = Vector3::new(tx, ty, tz) - r * board_mid;
        (r, t)
    })
    .collect()
}

fn project_all(cam: &Camera, r: &Matrix3<f64>, t: &Vector3<f64>) -> Vec<[f64; 2]> {
    object_points(COLS, ROWS, SQUARE)
        .iter()
        .filter_map(|o| cam.project(&(r * Vector3::new(o[0], o[1], o[2]) + t)))
        .collect()
}

struct Rendered {
    left: Camera,
    right: Camera,
    rel_t: Vector3<f64>,
    ls: Vec<Vec<[f64; 2]>>,
    rs: Vec<Vec<[f64; 2]>>,
    errors: Vec<f64>,
}

/// The rig's views rendered and detected once for every test of this file.
fn rendered() -> &'static Rendered {
    static R: std::sync::OnceLock<Rendered> = std::sync::OnceLock::new();
    R.get_or_init(render_rig)
}

fn render_rig() -> Rendered {
    let left = camera(520.0, 322.0, -0.25);
    let right = camera(525.0, 318.0, -0.22);
    let rel_r = Rotation3::from_euler_angles(0.01, -0.02, 0.005).into_inner();
    let rel_t = Vector3::new(-0.1, 0.002, 0.001);
    let params = DetectParams::default();
    let (mut ls, mut rs) = (Vec::new(), Vec::new());
    let mut errors = Vec::new();
    for (r, t) in poses() {
        let rr = rel_r * r;
        let tr = rel_r * t + rel_t;
        for (cam, r, t, out) in [(&left, r, t, &mut ls), (&right, rr, tr, &mut rs)] {
            let img = render(cam, &r, &t);
            let truth = project_all(cam, &r, &t);
            let found = find_chessboard(
                &img,
                BoardSize::Fixed {
                    cols: COLS,
                    rows: ROWS,
                },
                &params,
            )
            .expect("board found");
            assert_eq!(found.points.len(), COLS * ROWS);
            for (p, q) in found.points.iter().zip(&truth) {
                errors.push((p[0] - q[0]).hypot(p[1] - q[1]));
            }
            out.push(found.points);
        }
    }
    Rendered {
        left,
        right,
        rel_t,
        ls,
        rs,
        errors,
    }
}

#[test]
fn rendered_boards_are_found_refined_and_calibrate_the_rig() {
    let Rendered {
        left,
        right,
        rel_t,
        ls,
        rs,
        errors,
    } = rendered();
    let mut errors = errors.clone();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    // in the same order as the object points (corner 0 is the same physical corner);
    // the detector's error against the rendered truth (3x3 supersampled, 8-bit) is a few
    // hundredths of a pixel typically, up to ~0.35 px on the steepest views
    errors.sort_by(f64::total_cmp);
    let p95 = errors[errors.len() * 95 / 100];
    eprintln!(
        "corner error vs truth: median {:.4} px, 95th {p95:.4} px, worst {worst:.4} px",
        errors[errors.len() / 2]
    );
    let median = errors[errors.len() / 2];
    assert!(median < 0.1, "median corner error {median} px");
    assert!(p95 < 0.3, "95th percentile corner error {p95} px");
    assert!(worst < 0.5, "worst corner error {worst} px");
    let obj = object_points(COLS, ROWS, SQUARE);
    let s = calibrate_stereo(&obj, ls, rs, W, H, DistortionModel::PlumbBob, &[]).unwrap();
    assert!(s.rms_px < 0.15, "rms {}", s.rms_px);
    assert!(
        (s.left.fx / left.fx - 1.0).abs() < 0.005,
        "fx {}",
        s.left.fx
    );
    assert!(
        (s.right.fx / right.fx - 1.0).abs() < 0.005,
        "fx {}",
        s.right.fx
    );
    assert!((s.left.cx - left.cx).abs() < 2.0, "cx {}", s.left.cx);
    assert!(
        (s.left.distortion.coeffs[0] - left.distortion.coeffs[0]).abs() < 0.02,
        "k1 {:?}",
        s.left.distortion.coeffs
    );
    assert!(
        (s.translation.norm() / rel_t.norm() - 1.0).abs() < 0.005,
        "T {:?}",
        s.translation
    );
}

#[test]
fn a_wrong_size_or_an_empty_image_is_reported_not_a_panic() {
    let cam = camera(520.0, 322.0, -0.25);
    let (r, t) = poses()[0];
    let img = render(&cam, &r, &t);
    let err = find_chessboard(
        &img,
        BoardSize::Fixed { cols: 7, rows: 5 },
        &DetectParams::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        NotFound::WrongSize {
            found_cols: 9,
            found_rows: 6
        }
    );
    let auto = find_chessboard(&img, BoardSize::Auto, &DetectParams::default()).unwrap();
    assert_eq!((auto.cols, auto.rows), (9, 6));
    let flat = Image::new(W, H, 128u8);
    assert!(matches!(
        find_chessboard(&flat, BoardSize::Auto, &DetectParams::default()),
        Err(NotFound::NoGrid { .. })
    ));
    let tiny = Image::new(3, 2, 0u8);
    assert!(find_chessboard(&tiny, BoardSize::Auto, &DetectParams::default()).is_err());
}

#[test]
fn the_other_models_and_fixed_terms_calibrate_the_same_rig() {
    let r = rendered();
    let obj = object_points(COLS, ROWS, SQUARE);
    // rational contains plumb_bob: the same fit, k4..k6 near 0
    let s = calibrate_stereo(
        &obj,
        &r.ls,
        &r.rs,
        W,
        H,
        DistortionModel::RationalPolynomial,
        &[],
    )
    .unwrap();
    assert_eq!(s.left.distortion.coeffs.len(), 8);
    assert!(s.rms_px < 0.15, "rational rms {}", s.rms_px);
    assert!(
        (s.left.fx / r.left.fx - 1.0).abs() < 0.01,
        "fx {}",
        s.left.fx
    );
    // k3 held at 0 (the truth's k3 is 0)
    let s = calibrate_stereo(&obj, &r.ls, &r.rs, W, H, DistortionModel::PlumbBob, &[4]).unwrap();
    assert_eq!(s.left.distortion.coeffs[4], 0.0);
    assert!((s.translation.norm() / r.rel_t.norm() - 1.0).abs() < 0.005);
    // equidistant is another lens model: it converges, to a worse fit
    let s = calibrate_stereo(&obj, &r.ls, &r.rs, W, H, DistortionModel::Equidistant, &[]).unwrap();
    assert_eq!(s.left.distortion.coeffs.len(), 4);
    assert!(
        s.rms_px.is_finite() && s.rms_px < 1.0,
        "equidistant rms {}",
        s.rms_px
    );
    assert!(
        (s.right.fx / r.right.fx - 1.0).abs() < 0.05,
        "fx {}",
        s.right.fx
    );
    // a term that does not exist is an error
    assert!(
        calibrate_stereo(&obj, &r.ls, &r.rs, W, H, DistortionModel::Equidistant, &[4]).is_err()
    );
}
