//! The OpenCV YAML and ROS camera_info writers read back through `load_calibration` to
//! the same rig, and their rectification is `stereo_rectify`'s (alpha −1).

use std::path::PathBuf;

use parallax_stereo::calib::{
    calibration_to_opencv_yaml, calibration_to_ros_yaml, calibration_to_toml,
};
use parallax_stereo::rectify::{stereo_rectify, ALPHA_DEFAULT};
use parallax_stereo::{load_calibration, CalibFormat};

fn mynteye() -> parallax_stereo::StereoCalibration {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml");
    load_calibration(&[path]).expect("load the MYNT EYE rig")
}

#[test]
fn written_rigs_read_back_the_same() {
    let rig = mynteye();
    let dir = tempfile::tempdir().unwrap();
    let rect = stereo_rectify(&rig, ALPHA_DEFAULT).unwrap().rectification;

    let yaml = dir.path().join("rig.yaml");
    std::fs::write(&yaml, calibration_to_opencv_yaml(&rig).unwrap()).unwrap();
    let back = load_calibration(&[yaml]).unwrap();
    assert_eq!(back.format, CalibFormat::OpenCvYaml);
    assert_eq!(back.left, rig.left);
    assert_eq!(back.right, rig.right);
    assert_eq!(back.extrinsics, rig.extrinsics);
    assert_eq!(back.image_size, rig.image_size);
    let r = back.rectification.as_ref().unwrap();
    assert!((r.p_left - rect.p_left).abs().max() < 1e-9);
    assert!((r.r_right - rect.r_right).abs().max() < 1e-12);

    let [l, rr] = calibration_to_ros_yaml(&rig, ["left", "right"]).unwrap();
    let (lp, rp) = (dir.path().join("l.yaml"), dir.path().join("r.yaml"));
    std::fs::write(&lp, l).unwrap();
    std::fs::write(&rp, rr).unwrap();
    let ros = load_calibration(&[lp, rp]).unwrap();
    assert_eq!(ros.format, CalibFormat::RosCameraInfo);
    assert_eq!(ros.left.k, rig.left.k);
    assert_eq!(ros.right.distortion, rig.right.distortion);
    assert!(
        (ros.baseline_m - rig.baseline_m).abs() < 1e-9,
        "{}",
        ros.baseline_m
    );
    let g = ros.geometry().unwrap();
    let rg = stereo_rectify(&rig, ALPHA_DEFAULT).unwrap().geometry;
    assert!((g.f_px - rg.f_px).abs() < 1e-9 && (g.cy_px - rg.cy_px).abs() < 1e-9);

    let toml = dir.path().join("rig.toml");
    std::fs::write(&toml, calibration_to_toml(&rig).unwrap()).unwrap();
    let t = load_calibration(&[toml]).unwrap();
    assert_eq!(t.left, rig.left);
    assert_eq!(t.extrinsics, rig.extrinsics);
}
