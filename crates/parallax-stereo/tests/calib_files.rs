//! Calibration parsers on every calibration file in shared/data, plus the formats that
//! have no file there (ROS camera_info, Parallax TOML) through written fixtures.

// Fixture values are quoted digit for digit from the files and OpenCV output.
#![allow(clippy::excessive_precision)]

use std::path::{Path, PathBuf};

use parallax_image::testdata::shared_data_or_skip;
use parallax_stereo::calib::{calibration_to_toml, load_kitti_cam_to_cam, load_kitti_projections};
use parallax_stereo::{load_calibration, CalibFormat, DistortionModel};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// Files that may be calibrations: calib*.txt, calib/ folders, YAML and XML.
fn candidates(root: &Path) -> Vec<PathBuf> {
    let mut all = Vec::new();
    walk(root, &mut all);
    let mut c: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let in_calib_dir = p
                .parent()
                .and_then(|d| d.file_name())
                .is_some_and(|d| d == "calib");
            name.starts_with("calib") && name.ends_with(".txt")
                || in_calib_dir
                || [".yml", ".yaml", ".xml"].iter().any(|e| name.ends_with(e))
                || name.contains("参数")
        })
        .collect();
    c.sort();
    c
}

#[test]
fn every_calibration_file_in_shared_data_parses_or_fails_clearly() {
    let Some(root) = shared_data_or_skip("") else {
        return;
    };
    let files = candidates(&root);
    assert!(
        files.len() >= 25,
        "found only {} candidate files",
        files.len()
    );
    let (mut ok, mut refused) = (0, 0);
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap().to_string_lossy().to_string();
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        // Stereo calibrations must load; image lists, mono calibrations, velodyne/imu
        // extrinsics and the Chinese factory text (transcribed into calib/mynteye_s.yml)
        // must be refused with an error naming the file.
        let must_load = name == "calib.txt"
            || rel.contains("/calib/")
            || name == "calib_cam_to_cam.txt"
            || name.eq_ignore_ascii_case("cameraParams.yml");
        match load_calibration(std::slice::from_ref(f)) {
            Ok(c) => {
                assert!(must_load, "{rel} loaded but is not a stereo calibration");
                assert!(
                    c.baseline_m > 0.05 && c.baseline_m < 0.6,
                    "{rel}: baseline {}",
                    c.baseline_m
                );
                assert!(
                    c.left.fx_px() > 100.0 && c.left.fx_px() < 2000.0,
                    "{rel}: fx {}",
                    c.left.fx_px()
                );
                if c.rectified {
                    let g = c.geometry().unwrap();
                    assert_eq!(g.f_px, c.left.fx_px());
                }
                ok += 1;
            }
            Err(e) => {
                assert!(!must_load, "{rel} should load: {e}");
                assert!(
                    e.to_string().contains(&name),
                    "{rel}: error `{e}` does not name the file"
                );
                refused += 1;
            }
        }
    }
    assert!(ok >= 17 && refused >= 5, "ok {ok}, refused {refused}");
}

#[test]
fn known_values_of_shared_calibrations() {
    let Some(root) = shared_data_or_skip("") else {
        return;
    };
    let kitti = load_calibration(&[root.join("kitti2012_000070/calib/000070.txt")]).unwrap();
    assert_eq!(kitti.format, CalibFormat::KittiProjections);
    assert!(kitti.rectified && kitti.image_size.is_none());
    assert!((kitti.baseline_m - 386.1448 / 718.856).abs() < 1e-9);
    let colour =
        load_kitti_projections(&root.join("kitti2012_000070/calib/000070.txt"), 2, 3).unwrap();
    assert!((colour.baseline_m - (45.38225 + 337.2877) / 718.856).abs() < 1e-6);

    let raw =
        load_calibration(&[root.join("kitti_raw_calib_2011_09_26/calib_cam_to_cam.txt")]).unwrap();
    assert!(!raw.rectified);
    assert_eq!(raw.left.distortion.model, DistortionModel::PlumbBob);
    let g = raw.geometry().unwrap();
    assert_eq!((g.width, g.height), (1242, 375));
    assert!((g.f_px - 721.5377).abs() < 1e-9 && (g.baseline_m - 387.5744 / 721.5377).abs() < 1e-9);
    let raw23 = load_kitti_cam_to_cam(
        &root.join("kitti_raw_calib_2011_09_26/calib_cam_to_cam.txt"),
        2,
        3,
    )
    .unwrap();
    assert!(
        (raw23.baseline_m - 0.5327).abs() < 0.002,
        "{}",
        raw23.baseline_m
    );

    let eth = load_calibration(&[
        root.join("eth3d_two_view_training/two_view_training/playground_1l/calib.txt")
    ])
    .unwrap();
    let g = eth.geometry().unwrap();
    assert_eq!((g.width, g.height), (941, 490));
    assert!((g.baseline_m - 0.0595549).abs() < 1e-9 && g.doffs_px == 0.0 && g.f_px == 542.019);

    let mynt = load_calibration(&[root.join("evision_mynteye_s_raw/CameraParams.yml")]).unwrap();
    assert!(!mynt.notes.is_empty(), "millimetre T must be noted");
    assert!(
        (mynt.baseline_m - 0.12164).abs() < 1e-4,
        "{}",
        mynt.baseline_m
    );
    let g = mynt.geometry().unwrap();
    assert!((g.f_px - 325.25643181549441).abs() < 1e-9);
    assert!((g.baseline_m - 39557.225235545382 / 325.25643181549441 / 1000.0).abs() < 1e-9);

    let chess = load_calibration(&[
        root.join("opencv_stereo_calib_chessboard/evision_stereo_1_opencv/cameraParams.yml")
    ])
    .unwrap();
    assert_eq!(
        chess.left.distortion.model,
        DistortionModel::RationalPolynomial
    );
    assert_eq!(chess.left.distortion.coeffs.len(), 12);
    assert!((chess.left.distortion.coeff(7) + 0.28946187075260310).abs() < 1e-12);
}

const ROS_LEFT: &str = "image_width: 640\nimage_height: 480\ncamera_name: left\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500.5, 0, 320.25, 0, 501, 240.5, 0, 0, 1]\ndistortion_model: rational_polynomial\ndistortion_coefficients:\n  rows: 1\n  cols: 8\n  data: [-0.1, 0.01, 0.001, 0.002, 0, 0.05, 0, 0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [480, 0, 322, 0, 0, 480, 241, 0, 0, 0, 1, 0]\n";

#[test]
fn ros_camera_info_pair_gives_baseline_from_projection() {
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("left.yaml");
    let r = dir.path().join("right.yaml");
    std::fs::write(&l, ROS_LEFT).unwrap();
    std::fs::write(
        &r,
        ROS_LEFT
            .replace("[480, 0, 322, 0,", "[480, 0, 322, -57.6,")
            .replace("left", "right"),
    )
    .unwrap();
    let c = load_calibration(&[l.clone(), r.clone()]).unwrap();
    assert_eq!(c.format, CalibFormat::RosCameraInfo);
    assert_eq!(c.left.distortion.model, DistortionModel::RationalPolynomial);
    assert!((c.baseline_m - 0.12).abs() < 1e-12, "{}", c.baseline_m);
    assert!(!c.rectified && c.extrinsics.is_none());
    let g = c.geometry().unwrap();
    assert_eq!(
        (g.f_px, g.cx_px, g.cy_px, g.width),
        (480.0, 322.0, 241.0, 640)
    );
    // Reversed order puts the right camera on the left: a negative baseline is refused.
    let e = load_calibration(&[r, l]).unwrap_err().to_string();
    assert!(e.contains("baseline"), "{e}");
}

#[test]
fn toml_round_trip_and_scaling() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml");
    let c = load_calibration(&[path]).unwrap();
    assert!((c.baseline_m - 0.120547).abs() < 1e-5);
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("rig.toml");
    std::fs::write(&t, calibration_to_toml(&c).unwrap()).unwrap();
    let back = load_calibration(&[t]).unwrap();
    assert_eq!(back.format, CalibFormat::ParallaxToml);
    assert_eq!((back.left.k, back.right.k), (c.left.k, c.right.k));
    assert_eq!(back.left.distortion, c.left.distortion);
    assert_eq!(back.extrinsics, c.extrinsics);

    let half = c.scaled(2).unwrap();
    assert_eq!(half.image_size.unwrap().width, 376);
    assert!((half.left.fx_px() - c.left.fx_px() / 2.0).abs() < 1e-12);
    assert!((half.left.cx_px() - ((c.left.cx_px() + 0.5) / 2.0 - 0.5)).abs() < 1e-12);
    assert!(c.scaled(3).is_err());
}
