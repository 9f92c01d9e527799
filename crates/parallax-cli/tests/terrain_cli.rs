//! End-to-end tests of `parallax terrain`: the contract files and keys, raster
//! orientation, errors, and a real KITTI pair through the `--disparity` path.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

mod common;
use common::{assert_fails_mentioning, parallax, read_json, stderr, Scratch};

use parallax_image::{read_pfm, Image};

/// Writes `s/name`, an ASCII PLY of a flat floor (4 points per 12.5 cm cell over
/// x ∈ [-2, 2], y ∈ [0.5, 9.5]) with a 0.4 m box at x ∈ [1, 1.5], y ∈ [8, 8.5], in `frame`.
fn floor_ply(s: &Scratch, name: &str, frame: &str) -> PathBuf {
    let path = s.join(name);
    let mut pts = Vec::new();
    for j in 0..144 {
        for i in 0..64 {
            let (x, y) = (
                -2.0 + (i as f32 + 0.5) * 0.0625,
                0.5 + (j as f32 + 0.5) * 0.0625,
            );
            let z = if (1.0..1.5).contains(&x) && (8.0..8.5).contains(&y) {
                0.4
            } else {
                0.0
            };
            pts.push([x, y, z]);
        }
    }
    let mut text = format!(
        "ply\nformat ascii 1.0\ncomment frame {frame}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        pts.len()
    );
    for p in &pts {
        writeln!(text, "{} {} {}", p[0], p[1], p[2]).unwrap();
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// `parallax terrain --cloud ply`, then `options`, then `--out out`.
fn cloud_args<'a>(ply: &'a Path, out: &'a Path, options: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["terrain", "--cloud", ply.to_str().unwrap()];
    args.extend(options);
    args.extend(["--out", out.to_str().unwrap()]);
    args
}

/// Of the cells `cols` x `rows` of a goodness raster: how many are safe (≥ 0.5) and how
/// many known (finite).
fn safe_and_known(g: &Image<f32>, rows: Range<usize>, cols: Range<usize>) -> (usize, usize) {
    let (mut safe, mut known) = (0, 0);
    for row in rows {
        for col in cols.clone() {
            let v = g.get(col, row);
            if v.is_finite() {
                known += 1;
                safe += usize::from(v >= 0.5);
            }
        }
    }
    (safe, known)
}

#[test]
fn cloud_path_writes_the_contract_files_with_forward_up() {
    let s = Scratch::new("cloud");
    let ply = floor_ply(&s, "floor.ply", "ground");
    let out = s.join("map");
    let o = parallax(&cloud_args(&ply, &out, &[]));
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "map.png",
        "goodness.pfm",
        "elevation.pfm",
        "count.pfm",
        "map.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let j = read_json(&out.join("map.json"));
    assert_eq!(j["cell_m"], 0.125);
    assert_eq!(j["cols"], 64);
    assert_eq!(j["rows"], 80);
    assert_eq!(j["x_min_m"], -4.0);
    assert_eq!(j["y_min_m"], 0.0);
    assert_eq!(j["min_points"], 3);
    assert_eq!(j["safe_above"], 0.5);
    assert_eq!(j["unsafe_below"], 0.2);
    let counts = &j["counts"];
    let total: u64 = ["safe", "somewhat_safe", "unsafe", "unknown"]
        .iter()
        .map(|k| counts[k].as_u64().unwrap())
        .sum();
    assert_eq!(total, 64 * 80);
    // The floor covers 32 x 72 cells; the box edge makes some unsafe.
    assert!(counts["safe"].as_u64().unwrap() > 1500, "{counts}");
    assert!(counts["unsafe"].as_u64().unwrap() > 10, "{counts}");
    // Raster: one pixel per cell, row 0 = far edge. The box (y ≈ 8.25 m, x ≈ 1.25 m) is
    // near the top: row (10 - 8.25) / 0.125 = 14, column (1.25 + 4) / 0.125 = 42.
    let g = read_pfm(out.join("goodness.pfm")).unwrap();
    assert_eq!((g.width(), g.height()), (64, 80));
    assert!(g.get(42, 14) < 0.2, "goodness at the box {}", g.get(42, 14));
    assert!(
        g.get(32, 40) > 0.9,
        "goodness of open floor {}",
        g.get(32, 40)
    );
    assert!(!g.get(2, 40).is_finite(), "no data left of x = -2 m");
    let e = read_pfm(out.join("elevation.pfm")).unwrap();
    assert!((e.get(42, 14) - 0.4).abs() < 1e-4);
    let c = read_pfm(out.join("count.pfm")).unwrap();
    assert_eq!(c.get(32, 40), 4.0);
    assert_eq!(c.get(2, 40), 0.0);
}

#[test]
fn options_reach_the_map() {
    let s = Scratch::new("options");
    let ply = floor_ply(&s, "floor.ply", "ground");
    let out = s.join("map");
    let o = parallax(&cloud_args(
        &ply,
        &out,
        &[
            "--cell-m",
            "0.25",
            "--extent-m",
            "6x12",
            "--min-points",
            "20",
            "--max-step-m",
            "0.5",
        ],
    ));
    assert!(o.status.success(), "{}", stderr(&o));
    let j = read_json(&out.join("map.json"));
    assert_eq!(
        (j["cols"].as_u64(), j["rows"].as_u64()),
        (Some(24), Some(48))
    );
    assert_eq!(j["x_min_m"], -3.0);
    assert_eq!(j["min_points"], 20);
    // 16 points per 25 cm cell < 20: everything unknown.
    assert_eq!(j["counts"]["unknown"], 24 * 48);
}

#[test]
fn camera_frame_cloud_needs_a_pose_and_bad_options_fail_clearly() {
    let s = Scratch::new("errors");
    let ply = floor_ply(&s, "cam.ply", "camera_optical");
    let out = s.join("map");
    assert_fails_mentioning(&cloud_args(&ply, &out, &[]), "--camera-height-m");
    let x = Path::new("x");
    assert_fails_mentioning(
        &cloud_args(&ply, x, &["--extent-m", "8by10"]),
        "WIDTHxDEPTH",
    );
    assert_fails_mentioning(&cloud_args(&ply, x, &["--cell-m", "0"]), "cell_m");
    assert_fails_mentioning(
        &cloud_args(&ply, x, &["--edge-smear-px=-1"]),
        "--edge-smear-px",
    );
    assert_fails_mentioning(&cloud_args(&ply, x, &["--plane-from", "cells"]), "means");
    let missing = Path::new("/nonexistent/c.ply");
    assert_fails_mentioning(&cloud_args(missing, x, &[]), "/nonexistent/c.ply");
}

#[test]
fn kitti_road_ahead_is_safe_from_ground_truth_disparity() {
    let Some(dir) = parallax_image::testdata::shared_data_or_skip("kitti2012_000070") else {
        return;
    };
    let s = Scratch::new("kitti");
    let out = s.join("map");
    let p = |rel: &str| dir.join(rel).display().to_string();
    let o = parallax(&[
        "terrain",
        "--left",
        &p("image_0/000070_10.png"),
        "--calib",
        &p("calib/000070.txt"),
        "--disparity",
        &p("disp_occ/000070_10.png"),
        "--camera-height-m",
        "1.65",
        "--tilt-deg",
        "0",
        "--extent-m",
        "16x30",
        "--cell-m",
        "0.25",
        "--overlay",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("overlay.png").is_file());
    let g = read_pfm(out.join("goodness.pfm")).unwrap();
    // The lane ahead, x ∈ [-1, 1] m, y ∈ [8, 14] m: rows (30 - y) / 0.25, cols (x + 8) / 0.25.
    let (safe, known) = safe_and_known(&g, 64..88, 28..36);
    assert!(
        known > 100 && safe * 10 >= known * 9,
        "safe {safe} of {known}"
    );
    let j = read_json(&out.join("map.json"));
    assert!(
        j["counts"]["unsafe"].as_u64().unwrap() > 100,
        "parked cars and walls: {}",
        j["counts"]
    );
}

// The camera → ground convention is one type now (`parallax_geometry::GroundFromCamera`),
// tested there against the frame equations written out by hand.

#[test]
fn eth3d_grass_is_safe_with_a_fitted_ground_plane() {
    let Some(dir) = parallax_image::testdata::shared_data_or_skip("eth3d_two_view_training") else {
        return;
    };
    let s = Scratch::new("eth3d");
    let out = s.join("map");
    let scene = |kind: &str, file: &str| {
        dir.join(kind)
            .join("playground_1l")
            .join(file)
            .display()
            .to_string()
    };
    let o = parallax(&[
        "terrain",
        "--left",
        &scene("two_view_training", "im0.png"),
        "--calib",
        &scene("two_view_training", "calib.txt"),
        "--disparity",
        &scene("two_view_training_gt", "disp0GT.pfm"),
        "--fit-ground",
        "--max-height-m",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ground plane fitted"));
    let g = read_pfm(out.join("goodness.pfm")).unwrap();
    // The lawn right of the path: x ∈ [2, 3.5] m, y ∈ [4, 8] m (cols 48..60, rows 16..48).
    let (safe, known) = safe_and_known(&g, 16..48, 48..60);
    assert!(
        known > 100 && safe * 10 >= known * 8,
        "safe {safe} of {known}"
    );
    // The rocks and logs left of centre, x ∈ [-1.5, -0.5] m, y ∈ [3, 5] m, are not.
    let unsafe_cells = (40..56)
        .flat_map(|row| (20..28).map(move |col| (col, row)))
        .filter(|&(c, r)| g.get(c, r) < 0.2)
        .count();
    assert!(unsafe_cells > 20, "unsafe {unsafe_cells}");
}
