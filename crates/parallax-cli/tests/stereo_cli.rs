//! `parallax calib show`, `rectify`, `disparity`, `cloud` end to end through the binary.

use std::path::{Path, PathBuf};

mod common;
use common::{stderr, stdout, Scratch as TempDir};

use parallax_image::{read_disparity_png16, read_pfm, save_gray_png, GrayImage, Image};
use parallax_matcher::MatcherParams;
use parallax_stereo::{
    load_calibration, read_ply, source::load_pair, EngineConfig, PointCloud, StereoEngine,
};

const SHIFT_PX: usize = 6;
const WIDTH: usize = 96;
const HEIGHT: usize = 64;
const F_PX: f64 = 400.0;
const BASELINE_MM: f64 = 100.0;

/// Runs the binary: (success, stdout, stderr).
fn parallax(args: &[&str]) -> (bool, String, String) {
    let out = common::parallax(args);
    (out.status.success(), stdout(&out), stderr(&out))
}

/// The median of coordinate `axis` (0 = x, 1 = y, 2 = z) over the cloud's points.
fn median_coordinate(cloud: &PointCloud, axis: usize) -> f64 {
    let mut v: Vec<f32> = cloud.points.iter().map(|p| p[axis]).collect();
    v.sort_by(f32::total_cmp);
    f64::from(v[v.len() / 2])
}

/// A textured rectified pair with a constant disparity, and its Middlebury calib.txt.
fn synthetic(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let texture = |x: usize, y: usize| ((x * 7919 + y * 104729) ^ (x * y * 31)) as u8;
    let left = Image::from_fn(WIDTH, HEIGHT, |x, y| texture(x + 1000, y));
    let right: GrayImage = Image::from_fn(WIDTH, HEIGHT, |x, y| texture(x + 1000 + SHIFT_PX, y));
    let (l, r, c) = (dir.join("l.png"), dir.join("r.png"), dir.join("calib.txt"));
    save_gray_png(&l, &left).unwrap();
    save_gray_png(&r, &right).unwrap();
    std::fs::write(
        &c,
        format!("cam0=[{F_PX} 0 48; 0 {F_PX} 32; 0 0 1]\ncam1=[{F_PX} 0 48; 0 {F_PX} 32; 0 0 1]\ndoffs=0\nbaseline={BASELINE_MM}\nwidth={WIDTH}\nheight={HEIGHT}\nndisp=16\n"),
    )
    .unwrap();
    (l, r, c)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn calib_show_json_has_the_contract_keys() {
    let dir = TempDir::new("calib");
    let (_, _, c) = synthetic(dir.path());
    let (ok, out, err) = parallax(&["calib", "show", s(&c), "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["fx_px"], F_PX);
    assert_eq!(v["fy_px"], F_PX);
    assert_eq!(v["cx_px"], 48.0);
    assert_eq!(v["cy_px"], 32.0);
    assert_eq!(v["baseline_m"], BASELINE_MM / 1000.0);
    assert_eq!(v["width"], WIDTH);
    assert_eq!(v["height"], HEIGHT);
    assert_eq!(v["rectified"], true);
    let (ok, out, _) = parallax(&["calib", "show", s(&c)]);
    assert!(
        ok && out.contains("baseline") && out.contains("0.1000 m"),
        "{out}"
    );
}

/// `--algorithm bm` (the engine's library default); `sgm`, the command's default, is
/// checked against the engine by `sgm_disparity_matches_the_engine_bit_exactly`.
#[test]
fn disparity_pfm_and_png_match_the_engine_bit_exactly() {
    let dir = TempDir::new("disparity");
    let (l, r, _) = synthetic(dir.path());
    let pfm = dir.path().join("d.pfm");
    let png = dir.path().join("d.png");
    for out in [&pfm, &png] {
        let (ok, stdout, err) = parallax(&[
            "disparity",
            "--left",
            s(&l),
            "--right",
            s(&r),
            "--algorithm",
            "bm",
            "--num-disparities",
            "16",
            "--window",
            "7",
            "--out",
            s(out),
            "--timings",
        ]);
        assert!(ok, "{err}");
        assert!(
            stdout.contains("disparity") && stdout.contains("rectify"),
            "{stdout}"
        );
    }
    let pair = load_pair(&l, &r, None, 1).unwrap();
    let config = EngineConfig {
        matcher: MatcherParams {
            correlation_window_size: 7,
            disparity_range: 16,
            ..MatcherParams::default()
        },
        ..EngineConfig::default()
    };
    let expected = StereoEngine::new(config)
        .unwrap()
        .process(&pair)
        .unwrap()
        .disparity;
    let from_pfm = read_pfm(&pfm).unwrap();
    assert_eq!(from_pfm.width(), WIDTH);
    for (a, b) in expected.data().iter().zip(from_pfm.data()) {
        assert!(
            a.to_bits() == b.to_bits() || (!a.is_finite() && !b.is_finite()),
            "{a} vs {b}"
        );
    }
    let from_png = read_disparity_png16(&png).unwrap();
    for (a, b) in expected.data().iter().zip(from_png.data()) {
        if a.is_finite() && *a > 0.0 {
            assert_eq!(((a * 256.0).round() / 256.0).to_bits(), b.to_bits());
        } else {
            assert!(!b.is_finite());
        }
    }
    let centre = from_pfm.get(WIDTH / 2, HEIGHT / 2);
    assert!((centre - SHIFT_PX as f32).abs() < 0.5, "{centre}");
}

#[test]
fn cloud_ply_binary_and_ascii_read_back() {
    let dir = TempDir::new("cloud");
    let (l, r, c) = synthetic(dir.path());
    let want_z = F_PX * BASELINE_MM / 1000.0 / SHIFT_PX as f64;
    for ascii in [false, true] {
        let out = dir.path().join(format!("c{ascii}.ply"));
        let mut args = vec![
            "cloud",
            "--left",
            s(&l),
            "--right",
            s(&r),
            "--calib",
            s(&c),
            "--num-disparities",
            "16",
            "--out",
            s(&out),
        ];
        if ascii {
            args.push("--ascii");
        }
        let (ok, stdout, err) = parallax(&args);
        assert!(ok, "{err}");
        let cloud = read_ply(&out).unwrap();
        assert!(cloud.points.len() > 100, "{stdout}");
        assert!(cloud.intensity.is_some());
        let median = median_coordinate(&cloud, 2);
        assert!(
            (median - want_z).abs() / want_z < 0.1,
            "median z {median} vs {want_z}"
        );
    }
    // Ground frame: camera 1 m up, level: the points are at the camera's height band.
    let out = dir.path().join("g.ply");
    let (ok, _, err) = parallax(&[
        "cloud",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--calib",
        s(&c),
        "--num-disparities",
        "16",
        "--camera-height-m",
        "1.0",
        "--tilt-deg",
        "0",
        "--out",
        s(&out),
    ]);
    assert!(ok, "{err}");
    let cloud = read_ply(&out).unwrap();
    assert_eq!(cloud.frame.name(), "ground");
    assert!((median_coordinate(&cloud, 1) - want_z).abs() / want_z < 0.1);
}

#[test]
fn rectify_writes_images_and_a_rectified_calib_txt() {
    let dir = TempDir::new("rectify");
    let bad =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../parallax-stereo/tests/bad/left_64x48.png");
    let calib =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../parallax-stereo/calib/mynteye_s.yml");
    // A size mismatch names the calibration and the image.
    let (ok, _, err) = parallax(&[
        "rectify",
        "--left",
        s(&bad),
        "--right",
        s(&bad),
        "--calib",
        s(&calib),
        "--out",
        s(dir.path()),
    ]);
    assert!(
        !ok && err.contains("752x480") && err.contains("64x48"),
        "{err}"
    );
    // A synthetic raw pair of the MYNT size.
    let img: GrayImage = Image::from_fn(752, 480, |x, y| ((x / 8 + y / 8) % 2 * 200) as u8);
    let (l, r) = (dir.path().join("L.png"), dir.path().join("R.png"));
    save_gray_png(&l, &img).unwrap();
    save_gray_png(&r, &img).unwrap();
    let out = dir.path().join("out");
    let (ok, stdout, err) = parallax(&[
        "rectify",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--calib",
        s(&calib),
        "--alpha",
        "0",
        "--out",
        s(&out),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("311.603"), "{stdout}");
    for f in ["left.png", "right.png", "calib.txt"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let rc = load_calibration(&[out.join("calib.txt")]).unwrap();
    assert!(rc.rectified);
    assert!((rc.baseline_m - 0.120547).abs() < 1e-5 && (rc.left.fx_px() - 311.6027).abs() < 1e-3);
}

#[test]
fn bad_inputs_fail_with_named_files() {
    let dir = TempDir::new("bad");
    let (l, _, c) = synthetic(dir.path());
    let missing = dir.path().join("nope.png");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&missing),
        "--out",
        "x.pfm",
    ]);
    assert!(!ok && err.contains("nope.png"), "{err}");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&l),
        "--num-disparities",
        "128",
        "--out",
        s(&dir.path().join("x.pfm")),
    ]);
    assert!(!ok && err.contains("disparity range"), "{err}");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&l),
        "--out",
        s(&dir.path().join("x.tif")),
    ]);
    assert!(!ok && err.contains(".pfm or .png"), "{err}");
    let (ok, _, err) = parallax(&["calib", "show", s(&dir.path().join("l.png"))]);
    assert!(!ok && err.contains("l.png"), "{err}");
    let (ok, _, err) = parallax(&[
        "cloud",
        "--left",
        s(&l),
        "--right",
        s(&l),
        "--calib",
        s(&c),
        "--tilt-deg",
        "5",
        "--out",
        "x.ply",
    ]);
    assert!(!ok && err.contains("camera-height-m"), "{err}");
}

#[test]
fn sgm_disparity_matches_the_engine_bit_exactly() {
    let dir = TempDir::new("disparity-sgm");
    let (l, r, _) = synthetic(dir.path());
    let pfm = dir.path().join("d.pfm");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--num-disparities",
        "16",
        "--out",
        s(&pfm),
    ]);
    assert!(ok, "{err}");
    let pair = load_pair(&l, &r, None, 1).unwrap();
    let config = EngineConfig {
        matcher: MatcherParams {
            disparity_range: 16,
            ..MatcherParams::sgm()
        },
        ..EngineConfig::default()
    };
    let expected = StereoEngine::new(config)
        .unwrap()
        .process(&pair)
        .unwrap()
        .disparity;
    let got = read_pfm(&pfm).unwrap();
    let same = expected
        .data()
        .iter()
        .zip(got.data())
        .all(|(a, b)| a.to_bits() == b.to_bits() || (!a.is_finite() && !b.is_finite()));
    assert!(same, "the command's default must be the engine's SGM");
    let valid = got.data().iter().filter(|v| v.is_finite()).count();
    let right = got
        .data()
        .iter()
        .filter(|v| (**v - SHIFT_PX as f32).abs() <= 0.5)
        .count();
    assert!(
        valid > 0 && right * 10 >= valid * 9,
        "{right} of {valid} at {SHIFT_PX} px"
    );
}

/// The output's folder is created before the work (and a folder given as the file is
/// refused before it), as every other command does.
#[test]
fn disparity_and_cloud_make_their_output_folder_first() {
    let dir = TempDir::new("out-folders");
    let (l, r, c) = synthetic(dir.path());
    let nested = dir.path().join("a/b/d.pfm");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--num-disparities",
        "16",
        "--out",
        s(&nested),
    ]);
    assert!(ok && nested.is_file(), "{err}");
    let ply = dir.path().join("c/d/cloud.ply");
    let (ok, _, err) = parallax(&[
        "cloud",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--calib",
        s(&c),
        "--num-disparities",
        "16",
        "--out",
        s(&ply),
    ]);
    assert!(ok && ply.is_file(), "{err}");
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&l),
        "--right",
        s(&r),
        "--num-disparities",
        "16",
        "--out",
        s(dir.path()),
    ]);
    assert!(!ok && err.contains("expected a .pfm or .png"), "{err}");
}

/// Left and right swapped passes silently no more: the command says so (both matchers).
#[test]
fn swapped_images_are_named_as_the_likely_cause() {
    let Some(d) = parallax_image::testdata::shared_data_or_skip("middlebury2003/cones") else {
        return;
    };
    let dir = TempDir::new("swapped");
    let out = dir.path().join("d.pfm");
    for algorithm in ["sgm", "bm"] {
        let (ok, _, err) = parallax(&[
            "disparity",
            "--algorithm",
            algorithm,
            "--left",
            s(&d.join("im6.png")),
            "--right",
            s(&d.join("im2.png")),
            "--num-disparities",
            "64",
            "--out",
            s(&out),
        ]);
        assert!(ok, "{err}");
        assert!(
            err.contains("left and right look swapped"),
            "{algorithm}: {err}"
        );
    }
    let (ok, _, err) = parallax(&[
        "disparity",
        "--left",
        s(&d.join("im2.png")),
        "--right",
        s(&d.join("im6.png")),
        "--num-disparities",
        "64",
        "--out",
        s(&out),
    ]);
    assert!(ok && !err.contains("warning"), "{err}");
}

/// An unknown image size is `null` everywhere in `calib show --json`, never 0.
#[test]
fn unknown_size_is_null_in_calib_show_json() {
    let Some(d) = parallax_image::testdata::shared_data_or_skip("kitti2012_000070/calib") else {
        return;
    };
    let (ok, out, err) = parallax(&["calib", "show", s(&d.join("000070.txt")), "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["width"].is_null(), "{v}");
    assert!(v["rectified_geometry"]["width"].is_null(), "{v}");
    assert!(v["rectified_geometry"]["f_px"].as_f64().unwrap() > 0.0);
}
