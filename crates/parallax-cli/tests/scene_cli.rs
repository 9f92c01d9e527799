//! `parallax render` and `parallax fidelity` end to end on a small scene.

use std::path::Path;
use std::process::Command;

mod common;
use common::{read_json, stderr, Scratch};

fn parallax() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parallax"))
}

/// Runs `command`, which must succeed.
#[track_caller]
fn run_ok(command: &mut Command) {
    let out = command.output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
}

fn render(dir: &Path, seed: &str) {
    run_ok(
        parallax()
            .args([
                "render",
                "--seed",
                seed,
                "--width",
                "320",
                "--height",
                "240",
                "--supersample",
                "1",
                "--grid-cell-m",
                "0.02",
                "--rocks",
                "20",
                "--out",
            ])
            .arg(dir),
    );
}

#[test]
fn render_writes_the_middlebury_layout_with_ground_truth() {
    let dir = Scratch::new("render");
    let scene = dir.path().join("s");
    render(&scene, "4");
    for f in [
        "im0.png",
        "im1.png",
        "disp0GT.pfm",
        "calib.txt",
        "rocks.json",
        "heightGT.pfm",
        "heightGT.json",
    ] {
        assert!(scene.join(f).is_file(), "{f} missing");
    }
    let calib = std::fs::read_to_string(scene.join("calib.txt")).unwrap();
    assert!(
        calib.contains("baseline=200")
            && calib.contains("camera_height_m=1.44")
            && calib.contains("tilt_deg=25"),
        "{calib}"
    );
    let rocks = read_json(&scene.join("rocks.json"));
    let list = rocks["rocks"].as_array().unwrap();
    assert_eq!(list.len(), 20);
    for key in ["id", "x_m", "y_m", "radius_m", "height_m"] {
        assert!(list[0].get(key).is_some(), "rocks.json lacks {key}");
    }
    // Same seed, same bytes.
    let again = dir.path().join("t");
    render(&again, "4");
    assert_eq!(
        std::fs::read(scene.join("im0.png")).unwrap(),
        std::fs::read(again.join("im0.png")).unwrap()
    );
}

#[test]
fn fidelity_writes_json_with_the_documented_keys_and_figures() {
    let dir = Scratch::new("fidelity");
    let scene = dir.path().join("rocks");
    render(&scene, "8");
    let json = dir.path().join("f.json");
    let figs = dir.path().join("figs");
    run_ok(
        parallax()
            .args([
                "fidelity",
                "--source",
                "gt",
                "--sizes",
                "320x240,160x120",
                "--cells-m",
                "0.125,0.25",
                "--fit",
                "--scenes",
            ])
            .arg(&scene)
            .arg("--json")
            .arg(&json)
            .arg("--out")
            .arg(&figs),
    );
    let doc = read_json(&json);
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    for key in [
        "scene",
        "size",
        "cell_m",
        "known_range_m",
        "recall",
        "false_alarm_rate",
        "eligible_rocks",
        "measured_detection_range_m",
        "predicted_detection_range_m",
    ] {
        assert!(results[0].get(key).is_some(), "result lacks {key}");
    }
    assert_eq!(results[0]["size"], "320x240");
    assert!(figs.join("rocks_maps.png").is_file());
    assert!(figs.join("recall_vs_range_125mm.png").is_file());
    // A size that is not a power-of-two decimation is a clear error.
    let bad = parallax()
        .args(["fidelity", "--sizes", "300x200", "--scenes"])
        .arg(&scene)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("power-of-two"), "{}", stderr(&bad));
}
