//! `parallax calibrate` on OpenCV's 13 chessboard pairs (9x6, 25 mm): every pair found,
//! OpenCV's numbers met (stereo RMS 0.447 px with `stereoCalibrate`, fx 536.1 px,
//! |T| 83.6 mm), every output format read back by `parallax calib show`, and the bad
//! inputs (a board-less image, a wrong --board, unequal counts, different sizes) answered
//! with a reported skip or a clear error, never a panic.

mod common;
use common::{parallax, stderr, stdout, Scratch};
use std::path::Path;

fn data() -> Option<std::path::PathBuf> {
    parallax_image::testdata::shared_data_or_skip("opencv_stereo_calib_chessboard")
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("read json");
    serde_json::from_str(&text).expect("parse json")
}

fn pattern(dir: &Path, p: &str) -> String {
    dir.join(p).display().to_string()
}

/// An 8-bit grey PGM of one level.
fn flat_pgm(path: &Path, w: usize, h: usize) {
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.extend(vec![128u8; w * h]);
    std::fs::write(path, bytes).expect("write pgm");
}

#[test]
fn calibrates_the_opencv_chessboards_and_every_format_reads_back() {
    let Some(d) = data() else { return };
    let s = Scratch::new("calibrate");
    let out = s.join("rig.yaml");
    let report = s.join("report.json");
    let plot = s.join("report.png");
    let o = parallax(&[
        "calibrate",
        "--left",
        &pattern(&d, "left*.jpg"),
        "--right",
        &pattern(&d, "right*.jpg"),
        "--board",
        "9x6",
        "--square-m",
        "0.025",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "all",
        "--json",
        report.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("RMS reprojection error"),
        "{}",
        stdout(&o)
    );
    let r = json(&report);
    assert_eq!(r["views_used"], 13, "{r}");
    assert_eq!(r["views_dropped"], 0);
    let rms = r["rms_px"].as_f64().unwrap();
    assert!(rms <= 0.46, "stereo RMS {rms} px");
    let fx = r["left"]["fx_px"].as_f64().unwrap();
    assert!((fx / 536.1 - 1.0).abs() <= 0.005, "fx {fx}");
    let b = r["baseline_m"].as_f64().unwrap() * 1e3;
    assert!((b / 83.6 - 1.0).abs() <= 0.005, "|T| {b} mm");
    assert_eq!(r["views"][0]["corners_left"].as_array().unwrap().len(), 54);
    assert!(r["coverage"]["left"].as_f64().unwrap() > 0.5);
    // the boards cover most of the image: every coefficient is fitted
    assert_eq!(
        r["held_at_zero"],
        serde_json::json!([]),
        "{}",
        r["held_at_zero"]
    );
    assert!(std::fs::metadata(&plot).unwrap().len() > 10_000);
    let ros = format!(
        "{},{}",
        s.join("rig_left.yaml").display(),
        s.join("rig_right.yaml").display()
    );
    for (file, format) in [
        (out.display().to_string(), "open_cv_yaml"),
        (s.join("rig.toml").display().to_string(), "parallax_toml"),
        (ros, "ros_camera_info"),
    ] {
        let o = parallax(&["calib", "show", &file, "--json"]);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        let c: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(c["format"], format, "{c}");
        let cfx = c["fx_px"].as_f64().unwrap();
        assert!((cfx - fx).abs() < 1e-6, "{file}: fx {cfx} against {fx}");
        let cb = c["baseline_m"].as_f64().unwrap() * 1e3;
        assert!(
            (cb - b).abs() < 1e-3,
            "{file}: baseline {cb} mm against {b}"
        );
        assert_eq!(c["width"], 640);
    }
}

#[test]
fn bad_inputs_are_skips_or_clear_errors() {
    let Some(d) = data() else { return };
    let s = Scratch::new("calibrate-bad");
    // four pairs and one pair without a board: the latter is reported and skipped
    for n in ["01", "02", "03", "04"] {
        for side in ["left", "right"] {
            let name = format!("{side}{n}.jpg");
            std::fs::copy(d.join(&name), s.join(&name)).unwrap();
        }
    }
    flat_pgm(&s.join("left99.pgm"), 640, 480);
    flat_pgm(&s.join("right99.pgm"), 640, 480);
    let report = s.join("r.json");
    let run = |left: &str, right: &str, board: &str| {
        parallax(&[
            "calibrate",
            "--left",
            &pattern(s.path(), left),
            "--right",
            &pattern(s.path(), right),
            "--board",
            board,
            "--square-m",
            "0.025",
            "--out",
            s.join("rig.yaml").to_str().unwrap(),
            "--json",
            report.to_str().unwrap(),
        ])
    };
    let o = run("left*", "right*", "9x6");
    assert!(o.status.success(), "{}", stderr(&o));
    let r = json(&report);
    assert_eq!(r["views_used"], 4, "{r}");
    assert_eq!(r["views_dropped"], 1);
    let reason = r["dropped"][0]["reason"].as_str().unwrap();
    assert!(reason.contains("no chessboard"), "{reason}");
    assert!(stdout(&o).contains("dropped left99.pgm"), "{}", stdout(&o));

    // the board size found from the images
    let o = run("left0*", "right0*", "auto");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&report)["board"]["cols"], 9);

    // a wrong --board names what the images show
    let o = run("left0*", "right0*", "7x5");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("9x6") && e.contains("--board"), "{e}");

    // unequal counts
    let o = run("left*", "right0*", "9x6");
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("5 images") && e.contains("4"), "{e}");

    // a malformed --board
    let o = run("left0*", "right0*", "nine");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--board"), "{}", stderr(&o));

    // different image sizes
    flat_pgm(&s.join("left99.pgm"), 320, 240);
    let o = run("left*", "right*", "9x6");
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("same size") && e.contains("320x240"), "{e}");

    // a pattern matching nothing
    let o = run("nothing*", "right*", "9x6");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("matches no file"), "{}", stderr(&o));
}

/// The Evision webcam's boards cover a third of the image: k2 and k3 are held at 0 by
/// default (they would only extrapolate where the scene is), `--fix none` fits them.
#[test]
fn low_coverage_holds_the_higher_radial_terms_unless_told_otherwise() {
    let Some(d) = parallax_image::testdata::shared_data_or_skip("evision_usb_webcam_stereo_calib")
    else {
        return;
    };
    let s = Scratch::new("calibrate-coverage");
    let run = |extra: &[&str], name: &str| {
        let report = s.join(name);
        let mut args = vec![
            "calibrate".to_string(),
            "--left".into(),
            pattern(&d, "left*.jpg"),
            "--right".into(),
            pattern(&d, "right*.jpg"),
            "--board".into(),
            "9x6".into(),
            "--square-m".into(),
            "0.025".into(),
            "--out".into(),
            s.join(&format!("{name}.yaml")).display().to_string(),
            "--json".into(),
            report.display().to_string(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = parallax(&refs);
        assert!(o.status.success(), "{}", stderr(&o));
        (json(&report), stderr(&o))
    };
    let (held, err) = run(&[], "held.json");
    assert_eq!(held["views_used"], 20);
    assert_eq!(held["held_at_zero"], serde_json::json!(["k2", "k3"]));
    assert!(err.contains("k2, k3 held at 0"), "{err}");
    let d_held = held["left"]["distortion"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    assert_eq!(d_held[1].as_f64(), Some(0.0), "k2 held: {d_held:?}");
    assert_eq!(d_held[4].as_f64(), Some(0.0), "k3 held: {d_held:?}");
    let (all, _) = run(&["--fix", "none"], "all.json");
    assert_eq!(all["held_at_zero"], serde_json::json!([]));
    assert!(
        all["rms_px"].as_f64() < held["rms_px"].as_f64(),
        "more terms fit the boards closer"
    );
}
