//! The `tests/bad/` corpus: every broken file gives an error that names the file and the
//! problem, never a panic.

use std::path::{Path, PathBuf};

use parallax_image::{load_gray, read_pfm};
use parallax_matcher::MatcherParams;
use parallax_stereo::{load_calibration, read_ply, source::load_pair, EngineConfig, StereoEngine};

fn bad(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad")
        .join(name)
}

fn mynt_calib() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml")
}

fn assert_err_mentions<T: std::fmt::Debug, E: std::fmt::Display>(
    r: Result<T, E>,
    needles: &[&str],
) {
    let e = r.expect_err("expected an error").to_string();
    for n in needles {
        assert!(e.contains(n), "error `{e}` does not mention `{n}`");
    }
}

#[test]
fn broken_calibrations_name_file_and_key() {
    let cases: &[(&str, &[&str])] = &[
        (
            "opencv_missing_T.yml",
            &["opencv_missing_T.yml", "missing key `T`"],
        ),
        (
            "opencv_singular_K.yml",
            &["opencv_singular_K.yml", "cameraMatrix1", "singular"],
        ),
        (
            "opencv_bad_matrix_size.yml",
            &[
                "opencv_bad_matrix_size.yml",
                "cameraMatrix1",
                "3x3 matrix has 7 values",
            ],
        ),
        (
            "opencv_broken_yaml.yml",
            &["opencv_broken_yaml.yml", "line"],
        ),
        (
            "calib_singular.txt",
            &["calib_singular.txt", "cam0", "singular"],
        ),
        (
            "calib_missing_cam1.txt",
            &["calib_missing_cam1.txt", "missing key `cam1`"],
        ),
        (
            "calib_bad_number.txt",
            &["calib_bad_number.txt", "line 4", "baseline"],
        ),
        (
            "calib_zero_baseline.txt",
            &["calib_zero_baseline.txt", "baseline"],
        ),
        (
            "kitti_short_P1.txt",
            &["kitti_short_P1.txt", "P1", "expected 12 numbers"],
        ),
        (
            "toml_missing_right.toml",
            &["toml_missing_right.toml", "right"],
        ),
        ("binary_junk.yml", &["binary_junk.yml", "UTF-8"]),
        // NaN, infinities and matrices that are no rotation never reach the rotation
        // routines (nalgebra's iteration never returned on them: a hang)
        (
            "opencv_nan_R.yml",
            &["opencv_nan_R.yml", "`R`", "non-finite"],
        ),
        (
            "opencv_not_a_rotation.yml",
            &["opencv_not_a_rotation.yml", "`R`", "not a rotation"],
        ),
        ("kitti_nan_P1.txt", &["kitti_nan_P1.txt", "non-finite"]),
        // absurd but finite values are refused with the accepted range
        (
            "calib_huge_focal.txt",
            &["calib_huge_focal.txt", "focal", "100000"],
        ),
        (
            "calib_huge_baseline.txt",
            &["calib_huge_baseline.txt", "baseline", "implausible"],
        ),
        ("ros_left_ok.yaml", &["ros_left_ok.yaml", "one camera"]),
        ("does_not_exist.yml", &["does_not_exist.yml"]),
        // Sizes and offsets are checked, never cast (1e30 as usize saturates, 640.5 truncates).
        (
            "calib_huge_width.txt",
            &["calib_huge_width.txt", "width/height", "1..=65536"],
        ),
        (
            "calib_fractional_width.txt",
            &["calib_fractional_width.txt", "640.5", "whole numbers"],
        ),
        (
            "calib_nan_doffs.txt",
            &["calib_nan_doffs.txt", "doffs", "finite"],
        ),
        (
            "opencv_huge_image_size.yml",
            &["opencv_huge_image_size.yml", "imageSize", "100000"],
        ),
    ];
    for (file, needles) in cases {
        assert_err_mentions(load_calibration(&[bad(file)]), needles);
    }
}

#[test]
fn nan_in_a_ros_camera_info_names_the_file() {
    for (right, needle) in [
        ("ros_right_nan_cx.yaml", "non-finite"),
        ("ros_right_nan_distortion.yaml", "distortion"),
    ] {
        assert_err_mentions(
            load_calibration(&[bad("ros_left_ok.yaml"), bad(right)]),
            &[right, needle],
        );
    }
}

#[test]
fn broken_ros_pairs_name_the_right_file() {
    assert_err_mentions(
        load_calibration(&[
            bad("ros_left_ok.yaml"),
            bad("ros_right_missing_projection.yaml"),
        ]),
        &["ros_right_missing_projection.yaml", "projection_matrix"],
    );
    assert_err_mentions(
        load_calibration(&[bad("ros_unknown_model.yaml"), bad("ros_left_ok.yaml")]),
        &[
            "ros_unknown_model.yaml",
            "distortion_model",
            "kannala_weird",
        ],
    );
    assert_err_mentions(
        load_calibration(&[bad("ros_left_ok.yaml"), bad("calib_singular.txt")]),
        &["calib_singular.txt"],
    );
}

#[test]
fn broken_images_and_pfm_are_errors() {
    assert_err_mentions(load_gray(bad("truncated.png")), &["truncated.png"]);
    assert_err_mentions(load_gray(bad("not_an_image.png")), &["not_an_image.png"]);
    for f in ["wrong_header.pfm", "short_data.pfm", "bad_scale.pfm"] {
        assert_err_mentions(read_pfm(bad(f)), &[f]);
    }
    // 18 bytes that claim 65536 x 65536 x 3 floats: refused before any allocation
    assert_err_mentions(
        read_pfm(bad("pfm_header_only.pfm")),
        &["pfm_header_only.pfm", "truncated", "has 18 bytes"],
    );
}

#[test]
fn broken_ply_files_are_errors() {
    assert_err_mentions(
        read_ply(&bad("truncated.ply")),
        &["truncated.ply", "ends after 0 of 10"],
    );
    assert_err_mentions(
        read_ply(&bad("ply_no_z.ply")),
        &["ply_no_z.ply", "x, y and z"],
    );
    assert_err_mentions(
        read_ply(&bad("ply_big_endian.ply")),
        &["ply_big_endian.ply", "binary_big_endian"],
    );
    assert_err_mentions(
        read_ply(&bad("ply_huge_count.ply")),
        &["ply_huge_count.ply", "vertex count"],
    );
}

#[test]
fn pair_problems_name_both_files() {
    assert_err_mentions(
        load_pair(&bad("left_64x48.png"), &bad("right_60x40.png"), None, 1),
        &["left_64x48.png", "right_60x40.png", "64x48", "60x40"],
    );
    assert_err_mentions(
        load_pair(&bad("left_64x48.png"), &bad("missing_right.png"), None, 1),
        &["missing_right.png"],
    );
    assert_err_mentions(
        load_pair(&bad("left_64x48.png"), &bad("truncated.png"), None, 1),
        &["truncated.png"],
    );
    let calib = load_calibration(&[mynt_calib()]).unwrap();
    assert_err_mentions(
        load_pair(
            &bad("left_64x48.png"),
            &bad("left_64x48.png"),
            Some(&calib),
            1,
        ),
        &["mynteye_s.yml", "752x480", "64x48", "left_64x48.png"],
    );
    assert_err_mentions(
        load_pair(&bad("left_64x48.png"), &bad("left_64x48.png"), None, 3),
        &["decimation"],
    );
}

#[test]
fn disparity_range_larger_than_the_image_is_an_error() {
    let pair = load_pair(&bad("left_64x48.png"), &bad("left_64x48.png"), None, 1).unwrap();
    let config = EngineConfig {
        matcher: MatcherParams {
            disparity_range: 128,
            ..MatcherParams::default()
        },
        ..EngineConfig::default()
    };
    let mut engine = StereoEngine::new(config).unwrap();
    assert_err_mentions(
        engine.process(&pair),
        &["disparity range [0, 128)", "64 px"],
    );
}

#[test]
fn engine_rejects_bad_alpha_and_ground_pose_up_front() {
    use parallax_geometry::GroundPose;
    // alpha is checked even when the pair will not need rectifying.
    for alpha in [5.0, -0.5, f64::NAN, f64::INFINITY] {
        let config = EngineConfig {
            alpha,
            ..EngineConfig::default()
        };
        assert_err_mentions(StereoEngine::new(config).map(|_| ()), &["alpha"]);
    }
    for (camera_height_m, tilt_deg, key) in [
        (0.0, 25.0, "camera_height_m"),
        (-1.0, 25.0, "camera_height_m"),
        (f64::NAN, 25.0, "camera_height_m"),
        (1.44, 1000.0, "tilt_deg"),
        (1.44, f64::NAN, "tilt_deg"),
    ] {
        let config = EngineConfig {
            ground: Some(GroundPose {
                camera_height_m,
                tilt_deg,
            }),
            ..EngineConfig::default()
        };
        assert_err_mentions(StereoEngine::new(config).map(|_| ()), &[key]);
    }
    // The limits themselves are valid.
    for tilt_deg in [-90.0, 0.0, 90.0] {
        let config = EngineConfig {
            alpha: 1.0,
            ground: Some(GroundPose {
                camera_height_m: 1.0,
                tilt_deg,
            }),
            ..EngineConfig::default()
        };
        assert!(StereoEngine::new(config).is_ok());
    }
}

#[test]
fn a_png_renamed_ply_is_not_a_ply_file() {
    let dir = std::env::temp_dir().join(format!("parallax-png-as-ply-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fake = dir.join("cloud.ply");
    std::fs::copy(bad("left_64x48.png"), &fake).unwrap();
    assert_err_mentions(read_ply(&fake), &["cloud.ply", "not a PLY file"]);
    let _ = std::fs::remove_dir_all(&dir);
}
