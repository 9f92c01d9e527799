//! `parallax render --frames` and `parallax terrain --sequence` end to end on a small
//! drive (320x240, three frames: seconds), and the pose file's errors naming the line.

use std::path::Path;

mod common;
use common::{assert_fails_mentioning, parallax, read_json, stderr, Scratch};

fn render_drive(dir: &Path, frames: &str) {
    let d = dir.to_string_lossy();
    let out = parallax(&[
        "render",
        "--seed",
        "5",
        "--width",
        "320",
        "--height",
        "240",
        "--supersample",
        "1",
        "--grid-cell-m",
        "0.04",
        "--tilt-deg",
        "15",
        "--frames",
        frames,
        "--step-m",
        "0.5",
        "--out",
        &d,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

fn sequence_args<'a>(dir: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "terrain",
        "--sequence",
        dir,
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

#[test]
fn a_rendered_drive_fuses_into_the_single_frame_files_plus_variance() {
    let s = Scratch::new("terrain-sequence");
    let drive = s.join("drive");
    render_drive(&drive, "3");
    for k in 0..3 {
        let f = drive.join(format!("frame_{k:03}"));
        for name in [
            "im0.png",
            "im1.png",
            "calib.txt",
            "disp0GT.pfm",
            "rocks.json",
            "heightGT.pfm",
        ] {
            assert!(f.join(name).is_file(), "{}", f.join(name).display());
        }
    }
    let poses = std::fs::read_to_string(drive.join("poses.txt")).unwrap();
    let lines: Vec<&str> = poses.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        lines,
        ["0 0 0 0 0 0 0 1", "1 0.5 0 0 0 0 0 1", "2 1 0 0 0 0 0 1"]
    );
    // Each frame's truth is in its own ground frame: the rocks come 0.5 m nearer a frame.
    let y = |k: usize| {
        read_json(&drive.join(format!("frame_{k:03}/rocks.json")))["rocks"][0]["y_m"]
            .as_f64()
            .unwrap()
    };
    assert!((y(0) - y(2) - 1.0).abs() < 1e-5, "{} {}", y(0), y(2));
    let (d, out) = (drive.to_string_lossy().into_owned(), s.join("fused"));
    let o = out.to_string_lossy().into_owned();
    let run = parallax(&sequence_args(&d, &o, &[]));
    assert!(run.status.success(), "{}", stderr(&run));
    let err = stderr(&run);
    assert_eq!(
        err.matches("frame ").count(),
        3,
        "one progress line a frame: {err}"
    );
    for name in [
        "map.png",
        "goodness.pfm",
        "elevation.pfm",
        "count.pfm",
        "map.json",
        "variance.pfm",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    // The same keys as a single-frame map, on a grid grown by the 1 m drive.
    let single = s.join("single");
    let f0 = drive.join("frame_000");
    let one = parallax(&[
        "terrain",
        "--left",
        &f0.join("im0.png").to_string_lossy(),
        "--right",
        &f0.join("im1.png").to_string_lossy(),
        "--calib",
        &f0.join("calib.txt").to_string_lossy(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
        "--out",
        &single.to_string_lossy(),
    ]);
    assert!(one.status.success(), "{}", stderr(&one));
    let (a, b) = (
        read_json(&out.join("map.json")),
        read_json(&single.join("map.json")),
    );
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    // the fused map.json: the single frame's keys and how it was fused
    let mut want = keys(&b);
    want.push("fusion".into());
    want.sort();
    assert_eq!(keys(&a), want);
    assert_eq!(a["fusion"]["frames"], 3);
    assert_eq!(a["fusion"]["uncertainty_sigmas"], 2.0);
    assert_eq!(a["rows"].as_u64().unwrap(), b["rows"].as_u64().unwrap() + 8);
}

#[test]
fn bad_pose_files_name_the_line() {
    let s = Scratch::new("terrain-sequence-poses");
    let drive = s.join("drive");
    render_drive(&drive, "2");
    let d = drive.to_string_lossy().into_owned();
    let o = s.join("out").to_string_lossy().into_owned();
    let cases = [
        (
            "count.txt",
            "# one pose for two frames\n0 0 0 0 0 0 0 1\n",
            "line 2",
        ),
        ("nan.txt", "0 0 0 0 0 0 0 1\n1 NaN 0 0 0 0 0 1\n", "line 2"),
        (
            "quat.txt",
            "# header\n0 0 0 0 0 0 0 1\n1 0.5 0 0 0 0 0.5 1\n",
            "line 3",
        ),
    ];
    for (name, text, needle) in cases {
        let path = s.join(name);
        std::fs::write(&path, text).unwrap();
        let p = path.to_string_lossy().into_owned();
        let msg = assert_fails_mentioning(&sequence_args(&d, &o, &["--poses", &p]), needle);
        assert!(msg.contains(name), "{msg}");
    }
    // The default pose file is DIR/poses.txt; a missing one is named.
    std::fs::remove_file(drive.join("poses.txt")).unwrap();
    assert_fails_mentioning(&sequence_args(&d, &o, &[]), "poses.txt");
    // A folder without frames says what it expected.
    let empty = s.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = empty.to_string_lossy().into_owned();
    assert_fails_mentioning(&sequence_args(&e, &o, &[]), "no frame folders");
}
