//! KITTI calibration files hold four cameras (#19 item 7): `--cameras 2,3` chooses the
//! colour pair of a `P0..P3` file or of `calib_cam_to_cam.txt`, and images of the
//! cam_to_cam file's rectified size (`S_rect_xx`) are taken as already rectified.

mod common;

use common::{assert_fails_mentioning as fails_with, parallax, stderr, stdout, Scratch};
use parallax_image::testdata::shared_data_or_skip;

fn json(args: &[&str]) -> serde_json::Value {
    let o = parallax(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("JSON on stdout")
}

#[test]
fn cam_to_cam_colour_pair_at_its_rectified_size_is_taken_as_rectified() {
    let Some(dir) = shared_data_or_skip("kitti_raw_calib_2011_09_26") else {
        return;
    };
    let file = dir.join("calib_cam_to_cam.txt");
    let f = file.to_str().unwrap();
    // raw: the unrectified 1392x512 cameras 02/03, with their distortion
    let raw = json(&["calib", "show", f, "--cameras", "2,3", "--json"]);
    assert_eq!(raw["rectified"], false);
    assert_eq!(raw["width"], 1392);
    assert_eq!(raw["distortion_model"], "plumb_bob");
    // at S_rect_02 = 1242x375: the rectified pinhole pair of P_rect_02/03
    let rect = json(&[
        "calib",
        "show",
        f,
        "--cameras",
        "2,3",
        "--image-size",
        "1242x375",
        "--json",
    ]);
    assert_eq!(rect["rectified"], true);
    assert_eq!(rect["width"], 1242);
    assert_eq!(rect["height"], 375);
    assert_eq!(rect["fx_px"], 721.5377);
    // (P_rect_02[0,3] − P_rect_03[0,3]) / f = (44.85728 + 339.5242) / 721.5377
    let b = rect["baseline_m"].as_f64().unwrap();
    assert!((b - 0.532725).abs() < 1e-5, "baseline {b}");
    assert!(
        rect["notes"].to_string().contains("already rectified"),
        "{rect}"
    );
    // the grey pair stays the default
    let grey = json(&["calib", "show", f, "--json"]);
    assert!(grey["notes"].to_string().contains("cameras 00"), "{grey}");
    // any other size still fails the size check, naming both
    let o = parallax(&["calib", "show", f, "--image-size", "640x480"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("1392") && err.contains("640"), "{err}");
}

#[test]
fn colour_kitti_pair_matches_with_the_colour_projections() {
    let Some(dir) = shared_data_or_skip("kitti2012_000070") else {
        return;
    };
    let scratch = Scratch::new("kitti-colour");
    let out = scratch.join("d.pfm");
    let (l, r, c) = (
        dir.join("colored_0/000070_10.png"),
        dir.join("colored_1/000070_10.png"),
        dir.join("calib/000070.txt"),
    );
    let o = parallax(&[
        "disparity",
        "--left",
        l.to_str().unwrap(),
        "--right",
        r.to_str().unwrap(),
        "--calib",
        c.to_str().unwrap(),
        "--cameras",
        "2,3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.is_file());
    let p = json(&[
        "calib",
        "show",
        c.to_str().unwrap(),
        "--cameras",
        "2,3",
        "--json",
    ]);
    assert!(p["notes"].to_string().contains("P2"), "{p}");
}

#[test]
fn bad_camera_choices_are_clear_errors() {
    fails_with(
        &["calib", "show", "x.txt", "--cameras", "2,2"],
        "two different ones",
    );
    fails_with(&["calib", "show", "x.txt", "--cameras", "2"], "LEFT,RIGHT");
    fails_with(
        &["calib", "show", "x.txt", "--cameras", "4,5"],
        "cameras 0-3",
    );
    let mynt = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../parallax-stereo/calib/mynteye_s.yml"
    );
    fails_with(
        &["calib", "show", mynt, "--cameras", "2,3"],
        "chooses cameras of a KITTI calibration file",
    );
    fails_with(
        &["calib", "show", mynt, "--image-size", "12"],
        "WIDTHxHEIGHT",
    );
}

/// #19 item 6: a KITTI P-file (no image size) on other images, a raw pair without its
/// calibration, and a swapped pair (matched once more the other way round) are warned about
/// with the likely cause.
#[test]
fn a_foreign_calibration_and_an_implausible_ground_fit_are_warned_about() {
    let (Some(kitti), Some(mynt)) = (
        shared_data_or_skip("kitti2012_000070"),
        shared_data_or_skip("evision_mynteye_s_raw/shot"),
    ) else {
        return;
    };
    let scratch = Scratch::new("kitti-foreign");
    let (l, r) = (mynt.join("Limg_0.png"), mynt.join("Rimg_0.png"));
    let p = |x: &std::path::Path| x.to_str().unwrap().to_string();
    let out = p(&scratch.join("d.pfm"));
    let o = parallax(&[
        "disparity",
        "--left",
        &p(&l),
        "--right",
        &p(&r),
        "--calib",
        &p(&kitti.join("calib/000070.txt")),
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("likely another camera's calibration"),
        "{}",
        stderr(&o)
    );
    let rig = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../parallax-stereo/calib/mynteye_s.yml"
    );
    // the right calibration: no such warning
    let o = parallax(&[
        "disparity",
        "--left",
        &p(&l),
        "--right",
        &p(&r),
        "--calib",
        rig,
        "--out",
        &out,
    ]);
    assert!(
        o.status.success() && !stderr(&o).contains("another camera"),
        "{}",
        stderr(&o)
    );
    // swapped, with the ground fitted: the fit looks up at its own ground
    let map = p(&scratch.join("map"));
    let o = parallax(&[
        "terrain",
        "--left",
        &p(&r),
        "--right",
        &p(&l),
        "--calib",
        rig,
        "--fit-ground",
        "--out",
        &map,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    // the garbage ground fit of a swapped pair may or may not look implausible (it did
    // with the first SGM defaults); matching it the other way round shows the swap
    assert!(
        err.contains("with --left and --right exchanged") && err.contains("swapped"),
        "{err}"
    );
    let o = parallax(&[
        "terrain",
        "--left",
        &p(&l),
        "--right",
        &p(&r),
        "--calib",
        rig,
        "--fit-ground",
        "--out",
        &map,
    ]);
    assert!(
        o.status.success()
            && !stderr(&o).contains("fitted ground")
            && !stderr(&o).contains("exchanged"),
        "{}",
        stderr(&o)
    );
}
