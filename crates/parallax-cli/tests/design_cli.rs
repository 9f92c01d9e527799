//! `parallax design` and `parallax sweep` through the built binary: the JSON contract, exit
//! codes and error messages.

mod common;
use common::{parallax, stderr, Scratch};

const CATALOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../parallax-design/catalog/cpus.toml"
);
const PRESET_FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../parallax-design/presets/hyperion.toml"
);

/// The keys issue 2 promises in `parallax design --json`.
const DESIGN_KEYS: [&str; 19] = [
    "fov_min_width_deg",
    "fov_min_width_static_deg",
    "fov_min_maneuver_deg",
    "fov_deg",
    "disparity_map_bytes",
    "alpha_ms_per_ns",
    "beta_ms",
    "network_ms",
    "t_stereo_ms",
    "t_response_ms",
    "d_response_m",
    "maneuver_coefficient",
    "kinematic",
    "h_resolve_m",
    "d_max_m",
    "y_max_m",
    "y_max_required_m",
    "meets_y_max",
    "power_w",
];

fn json(args: &[&str]) -> serde_json::Value {
    let out = parallax(args);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn stderr_of_failure(args: &[&str]) -> String {
    let out = parallax(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn round(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}

#[test]
fn design_json_has_the_contract_keys() {
    let v = json(&["design", "--preset", "hyperion", "--json"]);
    for key in DESIGN_KEYS {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(round(v["d_response_m"].as_f64().unwrap() * 100.0, 1), 3.2);
    assert_eq!(round(v["fov_deg"].as_f64().unwrap(), 1), 62.6);
    assert_eq!(v["meets_y_max"], serde_json::Value::Bool(true));
}

#[test]
fn design_set_and_robot_file() {
    let v = json(&[
        "design",
        "--robot",
        PRESET_FILE,
        "--set",
        "camera.columns=80",
        "--set",
        "camera.rows=60",
        "--set",
        "compute.clock_mhz=200",
        "--json",
    ]);
    assert_eq!(round(v["t_stereo_ms"].as_f64().unwrap(), 1), 15.9);
    assert_eq!(v["disparity_map_bytes"].as_u64(), Some(9600));
}

#[test]
fn design_profile_from_fit() {
    let dir = Scratch::new("profile");
    let profile = dir.path().join("profile.toml");
    std::fs::write(
        &profile,
        "[machine]\ncpu_model = \"x\"\n[compute]\nalpha_ms_per_ns = 10.0\nbeta_ms = 1.0\n\
         reference_columns = 320\nterrain_factor = 1.5\nnetwork_ms = 0.0\n",
    )
    .unwrap();
    let v = json(&["design", "--profile", profile.to_str().unwrap(), "--json"]);
    // 10 ms/ns · 2 ns + 1 ms = 21 ms; x1.5 terrain → 31.5 ms.
    assert!((v["t_stereo_ms"].as_f64().unwrap() - 21.0).abs() < 1e-9);
    assert!((v["t_response_ms"].as_f64().unwrap() - 31.5).abs() < 1e-9);
}

#[test]
fn human_report_names_the_equations() {
    let out = parallax(&["design"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["eq. 6", "eq. 9", "eq. 10", "eq. 12", "eq. 13", "eq. 14"] {
        assert!(text.contains(needle), "missing {needle}");
    }
}

#[test]
fn bad_input_fails_with_a_clear_message() {
    let e = stderr_of_failure(&["design", "--set", "camera.colour=red"]);
    assert!(e.contains("unknown key `camera.colour`"), "{e}");
    let e = stderr_of_failure(&["design", "--set", "robot.velocity_m_s=-1"]);
    assert!(
        e.contains("robot.velocity_m_s") && e.contains("0 <="),
        "{e}"
    );
    let e = stderr_of_failure(&["design", "--set", "compute.cpus=0"]);
    assert!(e.contains("1 <= compute.cpus"), "{e}");
    let e = stderr_of_failure(&["design", "--set", "camera.fov_deg=180"]);
    assert!(e.contains("camera.fov_deg < 180"), "{e}");

    let dir = Scratch::new("bad");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[robot]\nvelocity_m_s = 0.3\nwidth_m = [1.75\n").unwrap();
    let e = stderr_of_failure(&["design", "--robot", bad.to_str().unwrap()]);
    assert!(e.contains("bad.toml:"), "{e}");
    assert!(e.contains("robot.width_m"), "{e}");
}

#[test]
fn sweep_json_and_plots() {
    let dir = Scratch::new("sweep");
    let plots = dir.path().join("plots");
    let v = json(&[
        "sweep",
        "--catalog",
        CATALOG,
        "--max-power-w",
        "25",
        "--json",
        "--plot",
        plots.to_str().unwrap(),
    ]);
    let front = v["pareto_front"].as_array().unwrap();
    assert!(!front.is_empty());
    for p in v["configurations"].as_array().unwrap() {
        if p["feasible"].as_bool().unwrap() {
            assert!(p["power_w"].as_f64().unwrap() <= 25.0);
        }
    }
    for name in [
        "fig6_ymax_vs_h",
        "fig7_dresponse_vs_clock",
        "power_vs_dresponse",
    ] {
        for ext in ["png", "svg"] {
            assert!(
                plots.join(format!("{name}.{ext}")).is_file(),
                "{name}.{ext}"
            );
        }
    }
    let e = stderr_of_failure(&["sweep", "--catalog", CATALOG, "--max-power-w", "-3"]);
    assert!(e.contains("--max-power-w"), "{e}");
}
