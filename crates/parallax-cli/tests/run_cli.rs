//! `parallax run --sequence`: every frame comes out with the files and maps of the
//! single-frame commands, the loop reports its measurements, and real time drops frames
//! (counted) rather than falling behind.

mod common;
use common::{parallax, read_json, stderr, stdout, Scratch};

fn render_drive(dir: &std::path::Path, frames: &str) {
    let o = parallax(&[
        "render",
        "--frames",
        frames,
        "--step-m",
        "0.25",
        "--width",
        "320",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn every_frame_comes_out_as_the_single_frame_commands_make_it() {
    let s = Scratch::new("run-seq");
    let drive = s.join("drive");
    render_drive(&drive, "3");
    let (out, json) = (s.join("frames"), s.join("loop.json"));
    let o = parallax(&[
        "run",
        "--sequence",
        drive.to_str().unwrap(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
        "--out",
        out.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--preset",
        "hyperion",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&json);
    // the measured response beside the paper's prediction for the robot (eq. 4 / 18 / 6)
    let resp = &r["response"];
    assert_eq!(resp["robot"], "hyperion");
    assert_eq!(resp["measured_t_response_ms"], r["latency"]["median_ms"]);
    let v = resp["velocity_m_s"].as_f64().unwrap();
    let t = resp["measured_t_response_ms"].as_f64().unwrap();
    let d = resp["measured_d_response_m"].as_f64().unwrap();
    assert!(
        (d - v * t / 1e3).abs() < 1e-9,
        "D = v T: {d} vs {v} x {t} ms"
    );
    let predicted = resp["predicted_t_response_ms"].as_f64().unwrap();
    assert!(
        (predicted - 106.2).abs() < 0.1,
        "Hyperion's eq. 18: {predicted}"
    );
    assert!(stdout(&o).contains("measured/predicted"), "{}", stdout(&o));
    assert_eq!(
        (
            r["frames_in"].as_u64(),
            r["frames_out"].as_u64(),
            r["dropped"].as_u64()
        ),
        (Some(3), Some(3), Some(0))
    );
    for key in ["median_ms", "p99_ms"] {
        assert!(r["latency"][key].as_f64().unwrap() > 0.0, "{key}");
    }
    let stages: Vec<&str> = r["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stage"].as_str().unwrap())
        .collect();
    assert_eq!(stages, ["decode", "stereo", "terrain"]);
    assert!(r["fps"].as_f64().unwrap() > 0.0);
    // frame 1's disparity equals `parallax disparity` on the same pair and calibration
    let f = drive.join("frame_001");
    let single = s.join("single.pfm");
    let o = parallax(&[
        "disparity",
        "--left",
        f.join("im0.png").to_str().unwrap(),
        "--right",
        f.join("im1.png").to_str().unwrap(),
        "--calib",
        f.join("calib.txt").to_str().unwrap(),
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = parallax_image::read_pfm(&single).unwrap();
    let b = parallax_image::read_pfm(out.join("frame_001/disparity.pfm")).unwrap();
    assert!(a
        .data()
        .iter()
        .zip(b.data())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    for file in ["map.png", "goodness.pfm", "map.json"] {
        assert!(out.join("frame_002").join(file).is_file(), "{file}");
    }
}

#[test]
fn real_time_faster_than_the_engine_drops_and_counts() {
    let s = Scratch::new("run-rt");
    let drive = s.join("drive");
    render_drive(&drive, "8");
    let json = s.join("rt.json");
    let o = parallax(&[
        "run",
        "--sequence",
        drive.to_str().unwrap(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
        "--realtime",
        "--fps",
        "1000",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = read_json(&json);
    let (inn, out, dropped) = (
        r["frames_in"].as_u64().unwrap(),
        r["frames_out"].as_u64().unwrap(),
        r["dropped"].as_u64().unwrap(),
    );
    assert_eq!(inn, 8);
    assert!(
        dropped > 0 && out + dropped == inn,
        "{out} out + {dropped} dropped of {inn}"
    );
}

#[test]
fn a_missing_mount_or_folder_is_a_clear_error() {
    let s = Scratch::new("run-bad");
    let o = parallax(&[
        "run",
        "--sequence",
        s.path().to_str().unwrap(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("no frame folders"),
        "{}",
        stderr(&o)
    );
    let o = parallax(&[
        "run",
        "--sequence",
        s.path().to_str().unwrap(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "15",
        "--queue",
        "0",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--queue"),
        "{}",
        stderr(&o)
    );
    let o = parallax(&["run", "--sequence", s.path().to_str().unwrap()]);
    assert!(
        !o.status.success() && stderr(&o).contains("--camera-height-m"),
        "{}",
        stderr(&o)
    );
}

/// A flag that only a bag uses, given with --sequence (and --fps, a sequence's, with
/// --bag), is an error naming it, not silently ignored; --namespace with --sequence
/// names only --out-bag's topics.
#[test]
fn a_flag_of_the_other_source_is_an_error_naming_it() {
    let s = Scratch::new("run-flags");
    let dir = s.join("drive");
    let dir = dir.to_str().unwrap();
    let mount = ["--camera-height-m", "1.44", "--tilt-deg", "15"];
    for flag in [
        &["--left-topic", "/x"][..],
        &["--right-topic", "/x"],
        &["--left-info-topic", "/x"],
        &["--right-info-topic", "/x"],
        &["--odom-topic", "/odom"],
        &["--sync-tolerance-ms", "5"],
        &["--rectified"],
    ] {
        let mut args = vec!["run", "--sequence", dir];
        args.extend_from_slice(flag);
        args.extend_from_slice(&mount);
        let err = common::assert_fails_mentioning(&args, flag[0]);
        assert!(err.contains("--sequence"), "{err}");
    }
    let mut args = vec!["run", "--bag", dir, "--fps", "30"];
    args.extend_from_slice(&mount);
    common::assert_fails_mentioning(&args, "--fps");
    let mut args = vec!["run", "--sequence", dir, "--namespace", "/robot"];
    args.extend_from_slice(&mount);
    common::assert_fails_mentioning(&args, "--out-bag");
}
