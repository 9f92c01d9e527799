//! Rectification against OpenCV-generated fixtures (cv2 5.1 `stereoRectify`,
//! CALIB_ZERO_DISPARITY, on calib/mynteye_s.yml; values printed by
//! scripts/check_rectification.py's calls), and the maps' geometry.

// Fixture values are quoted digit for digit from the files and OpenCV output.
#![allow(clippy::excessive_precision)]

use std::path::Path;

use nalgebra::Vector3;
use parallax_stereo::rectify::stereo_rectify;
use parallax_stereo::{load_calibration, Rectifier};

/// (alpha, P1 f, P1 cx, P1 cy, P2[0,3]) from OpenCV.
const OPENCV_P: [(f64, f64, f64, f64, f64); 3] = [
    (
        -1.0,
        362.2374714864874,
        363.2632637023926,
        241.42853546142578,
        -43.66647809723978,
    ),
    (
        0.0,
        311.6027129909656,
        363.2632637023926,
        241.42853546142578,
        -37.56263256262284,
    ),
    (
        1.0,
        237.6922702982266,
        363.2632637023926,
        241.42853546142578,
        -28.65298355873679,
    ),
];
/// OpenCV computes the corner points in float32: agreement to this many px.
const TOLERANCE_PX: f64 = 1e-4;

#[test]
fn bouguet_matches_opencv_stereo_rectify() {
    let c = load_calibration(&[Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml")])
        .unwrap();
    for (alpha, f, cx, cy, p2_03) in OPENCV_P {
        let b = stereo_rectify(&c, alpha).unwrap();
        let p1 = b.rectification.p_left;
        let p2 = b.rectification.p_right;
        for (got, want, what) in [
            (p1[(0, 0)], f, "f"),
            (p1[(0, 2)], cx, "cx"),
            (p1[(1, 2)], cy, "cy"),
            (p2[(0, 3)], p2_03 / 1.0, "P2[0,3]"),
        ] {
            assert!(
                (got - want).abs() < TOLERANCE_PX * want.abs().max(1.0),
                "alpha {alpha} {what}: {got} vs {want}"
            );
        }
        // The rectified frames: the baseline is along x in both.
        let t = b.rectification.r_right * c.extrinsics.as_ref().unwrap().translation_m;
        assert!(t.y.abs() < 1e-12 && t.z.abs() < 1e-12, "{t:?}");
        assert!((b.geometry.baseline_m - 0.120547).abs() < 1e-5);
    }
    assert!(stereo_rectify(&c, 1.5).is_err());
}

#[test]
fn rectified_rays_of_both_maps_meet_on_the_same_row() {
    // A 3-D point seen by both raw cameras must land on the same rectified row.
    let c = load_calibration(&[Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml")])
        .unwrap();
    let rect = Rectifier::new(&c, 0.0).unwrap();
    let g = rect.geometry();
    let b = stereo_rectify(&c, 0.0).unwrap();
    let ext = c.extrinsics.as_ref().unwrap();
    for p_left in [
        Vector3::new(0.3, -0.2, 2.0),
        Vector3::new(-0.5, 0.4, 3.0),
        Vector3::new(0.0, 0.0, 1.5),
    ] {
        let rl = b.rectification.r_left * p_left;
        let rr = b.rectification.r_right * (ext.rotation * p_left + ext.translation_m);
        let (yl, yr) = (
            g.cy_px + g.f_px * rl.y / rl.z,
            g.cy_px + g.f_px * rr.y / rr.z,
        );
        assert!((yl - yr).abs() < 1e-9, "{yl} vs {yr}");
        let d = g.f_px * rl.x / rl.z - g.f_px * rr.x / rr.z;
        assert!((g.depth_m(d).unwrap() - rl.z).abs() < 1e-9);
    }
    let (ml, _) = rect.maps().unwrap();
    // The centre of the rectified image samples near the raw principal point region.
    let (cx, cy) = (ml.map_x.get(376, 240), ml.map_y.get(376, 240));
    assert!(
        (cx - 388.0).abs() < 30.0 && (cy - 241.0).abs() < 10.0,
        "{cx} {cy}"
    );
}

#[test]
fn two_threads_rectify_as_one() {
    // the MYNT EYE's 752x480 is above the size that remaps the two images at once
    let c = load_calibration(&[Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml")])
        .unwrap();
    let left = parallax_image::Image::from_fn(752, 480, |x, y| ((x * 7 + y * 3) % 251) as u8);
    let right = parallax_image::Image::from_fn(752, 480, |x, y| ((x * 5 + y * 11) % 241) as u8);
    let mut one = Rectifier::new(&c, 0.0).unwrap();
    one.set_parallel(false);
    let mut two = Rectifier::new(&c, 0.0).unwrap();
    two.set_parallel(true);
    let a = one.rectify(&left, &right).unwrap();
    let b = two.rectify(&left, &right).unwrap();
    assert!(a.left == b.left && a.right == b.right);
    let mut into = parallax_stereo::RectifiedPair::default();
    two.rectify_into(&left, &right, &mut into).unwrap();
    assert!(into.left == a.left && into.right == a.right);
    assert!(into.left_valid.is_some() && into.right_valid == a.right_valid);
}
