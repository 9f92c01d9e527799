//! Rendering against geometry: flat ground has the analytic disparity, scenes are
//! deterministic per seed, and a scene survives the write/load round trip.

use std::path::Path;

use parallax_scene::{load_scene, render_scene, write_scene, Scene, SceneCalib, SceneParams};

fn small(seed: u64) -> SceneParams {
    SceneParams {
        seed,
        width: 160,
        height: 120,
        supersample: 1,
        grid_cell_m: 0.02,
        grid_forward_m: 10.0,
        grid_half_width_m: 5.0,
        rocks: 6,
        ..SceneParams::default()
    }
}

/// The descent of image row `v`'s ray, yn cos(tilt) + sin(tilt): flat ground seen there is at
/// Z = H / descent (below the horizon only).
fn row_descent(p: &SceneParams, c: &SceneCalib, v: usize) -> f64 {
    let (s, co) = p.tilt_deg.to_radians().sin_cos();
    let yn = (v as f64 - c.cy_px) / c.focal_px;
    yn * co + s
}

/// The small scene of `seed`, rendered and written to a fresh temporary directory.
fn written(seed: u64) -> (Scene, tempfile::TempDir) {
    let scene = render_scene(&small(seed)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_scene(&scene, dir.path()).unwrap();
    (scene, dir)
}

/// Replaces the scene's calib.txt in `dir` by `calib`; the error loading it gives.
fn load_error_with_calib(dir: &Path, calib: &str) -> String {
    std::fs::write(dir.join("calib.txt"), calib).unwrap();
    load_scene(dir).unwrap_err().to_string()
}

#[test]
fn flat_ground_disparity_is_f_b_over_z_per_row() {
    let p = SceneParams {
        rocks: 0,
        ground_roughness_m: 0.0,
        width: 320,
        height: 240,
        ..small(3)
    };
    let scene = render_scene(&p).unwrap();
    let d = scene.disparity_gt.as_ref().unwrap();
    let c = &scene.calib;
    let mut checked = 0;
    for v in 0..p.height {
        let descent = row_descent(&p, c, v);
        for u in (0..p.width).step_by(7) {
            let got = d.get(u, v);
            if descent <= 1e-3 {
                assert!(!got.is_finite(), "row {v} is sky but has disparity {got}");
                continue;
            }
            let z = p.camera_height_m / descent;
            let expected = c.focal_px * p.baseline_m / z;
            assert!(
                (f64::from(got) - expected).abs() < 0.05,
                "pixel ({u},{v}): disparity {got}, analytic {expected}"
            );
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} ground pixels checked");
}

#[test]
fn same_seed_same_bytes_other_seed_differs() {
    let a = render_scene(&small(42)).unwrap();
    let b = render_scene(&small(42)).unwrap();
    let c = render_scene(&small(43)).unwrap();
    assert_eq!(a.left, b.left);
    assert_eq!(a.right, b.right);
    assert_eq!(a.rocks, b.rocks);
    let bits = |s: &Scene| {
        s.disparity_gt
            .as_ref()
            .unwrap()
            .data()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(a.left, c.left);
    assert_ne!(a.rocks, c.rocks);
}

#[test]
fn rocks_are_nearer_than_the_ground_behind_them() {
    // A rock's top pixel must have a larger disparity than flat ground at that row.
    let p = SceneParams {
        ground_roughness_m: 0.0,
        ..small(9)
    };
    let scene = render_scene(&p).unwrap();
    let rocks = scene.rocks.as_ref().unwrap();
    assert!(!rocks.is_empty());
    let h = scene.height_gt.as_ref().unwrap();
    for r in rocks {
        let top = h.height_at(r.x_m, r.y_m).unwrap();
        assert!((top - r.height_m).abs() < 0.02, "rock {r:?} top {top}");
    }
    let d = scene.disparity_gt.as_ref().unwrap();
    let c = &scene.calib;
    let mut above_ground = 0;
    for v in 0..p.height {
        let flat = c.focal_px * p.baseline_m * row_descent(&p, c, v) / p.camera_height_m;
        for u in 0..p.width {
            let got = f64::from(d.get(u, v));
            if got.is_finite() && got > flat + 0.1 {
                above_ground += 1;
            }
        }
    }
    assert!(above_ground > 20, "no pixel sees a rock ({above_ground})");
}

#[test]
fn write_then_load_round_trips_and_images_have_texture() {
    let (scene, dir) = written(5);
    let back = load_scene(dir.path()).unwrap();
    assert_eq!(back.left, scene.left);
    assert_eq!(back.right, scene.right);
    assert_eq!(back.rocks, scene.rocks);
    assert_eq!(back.height_gt, scene.height_gt);
    assert_eq!(back.calib.camera_height_m, Some(1.44));
    assert!((back.calib.focal_px - scene.calib.focal_px).abs() < 1e-4);
    assert!(back.unavailable_scores().is_empty());
    // Texture: grey levels spread widely on the ground.
    let v: Vec<f64> = scene.left.data().iter().map(|&g| f64::from(g)).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    assert!(sd > 15.0, "grey standard deviation {sd}");
}

#[test]
fn foreign_directory_without_ground_truth_loads_and_says_what_is_missing() {
    let (_, dir) = written(6);
    for f in ["rocks.json", "heightGT.pfm", "disp0GT.pfm"] {
        std::fs::remove_file(dir.path().join(f)).unwrap();
    }
    // An ETH3D-style calib without the extra keys, plus an unknown key.
    std::fs::write(
        dir.path().join("calib.txt"),
        "cam0=[100 0 79.5; 0 100 59.5; 0 0 1]\ncam1=[100 0 79.5; 0 100 59.5; 0 0 1]\ndoffs=0\nbaseline=60\nwidth=160\nheight=120\nndisp=160\nisint=0\n",
    )
    .unwrap();
    let back = load_scene(dir.path()).unwrap();
    assert!(back.rocks.is_none() && back.height_gt.is_none() && back.disparity_gt.is_none());
    let missing = back.unavailable_scores().join("\n");
    assert!(
        missing.contains("rocks.json")
            && missing.contains("heightGT")
            && missing.contains("camera_height_m"),
        "{missing}"
    );
    assert!((back.calib.baseline_m - 0.06).abs() < 1e-12);
}

#[test]
fn bad_calib_and_bad_params_are_errors_naming_the_problem() {
    let (_, dir) = written(7);
    let e = load_error_with_calib(
        dir.path(),
        "cam0=[100 0 x; 0 100 59.5; 0 0 1]\nbaseline=60\n",
    );
    assert!(
        e.contains("calib.txt: line 1") && e.contains("\"x\""),
        "{e}"
    );
    let e = load_error_with_calib(
        dir.path(),
        "cam0=[100 0 1; 0 100 59.5; 0 0 1]\ncam1=[100 0 1; 0 100 59.5; 0 0 1]\n",
    );
    assert!(e.contains("baseline"), "{e}");
    let e = load_error_with_calib(
        dir.path(),
        "cam0=[100 0 1; 0 100 59.5; 0 0 1]\ncam1=[100 0 1; 0 100 59.5; 0 0 1]\nbaseline=60\nndisp=6.5\n",
    );
    assert!(e.contains("ndisp"), "{e}");
    let e = render_scene(&SceneParams {
        supersample: 2,
        ..small(1)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("supersample"), "{e}");
}
