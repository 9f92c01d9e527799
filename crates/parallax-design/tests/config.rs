//! Loading robots: malformed TOML, impossible values, profiles and `--set`.

use parallax_design::{evaluate, load_robot, presets, DesignError, RobotLoader};

const HYPERION_TOML: &str = include_str!("../presets/hyperion.toml");

fn with_line(section: &str, key: &str, new_line: &str) -> String {
    let mut current = String::new();
    HYPERION_TOML
        .lines()
        .map(|line| {
            if line.starts_with('[') {
                current = line.trim_matches(['[', ']']).to_string();
            }
            if current == section && line.split('=').next().map(str::trim) == Some(key) {
                new_line.to_string()
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

fn error_of(text: &str) -> String {
    RobotLoader::from_toml_str(text, "robot.toml")
        .and_then(|l| l.build())
        .unwrap_err()
        .to_string()
}

#[test]
fn malformed_toml_names_file_line_and_key() {
    let text = with_line("camera", "baseline_m", "baseline_m = = 0.2");
    let err = RobotLoader::from_toml_str(&text, "robot.toml").unwrap_err();
    let line = line_of(&text, "baseline_m = =");
    match &err {
        DesignError::Toml { file, line: l, .. } => {
            assert_eq!(file, "robot.toml");
            assert_eq!(*l, line);
        }
        other => panic!("expected a TOML error, got {other:?}"),
    }
    let message = err.to_string();
    assert!(
        message.starts_with(&format!("robot.toml:{line}:")),
        "{message}"
    );
    assert!(message.contains("camera.baseline_m"), "{message}");
}

#[test]
fn wrong_type_names_key_and_line() {
    let text = with_line("camera", "columns", "columns = \"eighty\"");
    let message = error_of(&text);
    let line = line_of(&text, "columns =");
    assert!(message.contains("camera.columns"), "{message}");
    assert!(
        message.contains(&format!("robot.toml line {line}")),
        "{message}"
    );
    assert!(message.contains("expected an integer"), "{message}");
}

#[test]
fn unknown_key_in_a_robot_section_is_an_error() {
    let text = with_line("camera", "columns", "colums = 80");
    let message = error_of(&text);
    assert!(message.contains("unknown key `camera.colums`"), "{message}");
    assert!(
        message.contains(&format!("line {}", line_of(&text, "colums"))),
        "{message}"
    );
    assert!(
        message.contains("camera.columns"),
        "lists the known keys: {message}"
    );
}

#[test]
fn impossible_values_name_key_and_range() {
    let cases = [
        (
            "robot",
            "velocity_m_s",
            "velocity_m_s = -0.3",
            "0 <= robot.velocity_m_s",
        ),
        ("compute", "cpus", "cpus = 0", "1 <= compute.cpus"),
        ("camera", "fov_deg", "fov_deg = 180", "camera.fov_deg < 180"),
        ("camera", "height_m", "height_m = 0", "0 < camera.height_m"),
        ("camera", "columns", "columns = -80", "1 <= camera.columns"),
        ("camera", "columns", "columns = 0", "1 <= camera.columns"),
    ];
    for (section, key, line, allowed) in cases {
        // fov_deg is absent from the preset file: append it to [camera].
        let text = if key == "fov_deg" {
            HYPERION_TOML.replace("[camera]\n", &format!("[camera]\n{line}\n"))
        } else {
            with_line(section, key, line)
        };
        let message = error_of(&text);
        assert!(message.contains(&format!("`{section}.{key}`")), "{message}");
        assert!(message.contains(allowed), "{line}: {message}");
        assert!(message.contains("out of range"), "{message}");
    }
}

#[test]
fn missing_key_is_named() {
    let text = with_line("robot", "width_m", "");
    let message = error_of(&text);
    assert!(message.contains("missing key `robot.width_m`"), "{message}");
}

#[test]
fn set_overrides_and_rejects_unknown_keys() {
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    loader.set("camera.columns=80").unwrap();
    loader.set("compute.clock_mhz = 200").unwrap();
    let robot = loader.build().unwrap();
    assert_eq!(robot.camera.columns, 80);
    assert_eq!(robot.compute.clock_mhz, 200.0);

    let err = loader.set("camera.colour=red").unwrap_err().to_string();
    assert!(err.contains("unknown key `camera.colour`"), "{err}");
    let err = loader.set("camera.columns").unwrap_err().to_string();
    assert!(err.contains("SECTION.KEY=VALUE"), "{err}");
    let err = loader.set("camera.columns=many").unwrap_err().to_string();
    assert!(err.contains("expected an integer"), "{err}");
    let err = loader.set("camera.fov_deg=200").unwrap_err().to_string();
    assert!(err.contains("0 < camera.fov_deg < 180"), "{err}");
}

#[test]
fn set_none_removes_optional_keys() {
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    loader.set("robot.friction=none").unwrap();
    let report = evaluate(&loader.build().unwrap());
    assert_eq!(report.maneuver_coefficient, None);
    assert_eq!(report.kinematic, None);
}

#[test]
fn power_given_either_way() {
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    loader.set("compute.chi_w_ns=10").unwrap();
    let robot = loader.build().unwrap();
    assert_eq!(robot.compute.power_w, None);
    assert_eq!(evaluate(&robot).power_w, 5.0);

    let both = HYPERION_TOML.replace("power_w = 21.0", "power_w = 21.0\nchi_w_ns = 42.0");
    assert!(error_of(&both).contains("not both"));
}

#[test]
fn profile_merges_compute_and_ignores_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("profile.toml");
    std::fs::write(
        &profile,
        "[machine]\ncpu = \"test cpu\"\nclock_mhz = 3000\n\n[fit]\nresidual_ms = 0.1\n\n\
         [compute]\nalpha_ms_per_ns = 2.0\nbeta_ms = 0.5\nreference_columns = 640\n\
         terrain_factor = 1.4\nexponent_total = 1.02\n",
    )
    .unwrap();
    let (robot, warnings) = load_robot(None, "hyperion", &[profile.as_path()], &[]).unwrap();
    assert_eq!(robot.compute.alpha_ms_per_ns, 2.0);
    assert_eq!(robot.compute.beta_ms, 0.5);
    assert_eq!(robot.compute.reference_columns, 640);
    assert_eq!(robot.compute.terrain_factor, 1.4);
    assert_eq!(
        robot.compute.clock_mhz,
        presets::hyperion().compute.clock_mhz
    );
    // [machine] and [fit] are the profile's own record (`parallax fit` writes them): no
    // warning about them (issue #19)
    assert!(
        !warnings
            .iter()
            .any(|w| w.contains("[machine]") || w.contains("[fit]")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("compute.exponent_total")),
        "{warnings:?}"
    );
    let report = evaluate(&robot);
    // 320x240 is a quarter of the 640x480 reference map (eq. 8).
    assert!((report.alpha_ms_per_ns - 0.5).abs() < 1e-12);

    // A profile value out of range is still an error.
    std::fs::write(&profile, "[compute]\ncpus = 0\n").unwrap();
    let err = load_robot(None, "hyperion", &[profile.as_path()], &[]).unwrap_err();
    assert!(err.to_string().contains("profile.toml line 2"), "{err}");
}

#[test]
fn robot_file_ignores_foreign_sections() {
    let text = format!("{HYPERION_TOML}\n[fit]\nresidual_ms = 0.2\n\n[wheels]\ncount = 4\n");
    let loader = RobotLoader::from_toml_str(&text, "robot.toml").unwrap();
    assert_eq!(loader.build().unwrap(), presets::hyperion());
    // the foreign [wheels] is named; a profile's [fit] record is skipped quietly
    assert_eq!(loader.warnings().len(), 1, "{:?}", loader.warnings());
    assert!(loader.warnings()[0].contains("[wheels]"));
}

#[test]
fn unknown_preset_and_missing_file() {
    assert!(RobotLoader::from_preset("rover")
        .unwrap_err()
        .to_string()
        .contains("hyperion"));
    let err = RobotLoader::from_file(std::path::Path::new("/nonexistent/robot.toml")).unwrap_err();
    // The file is the message, the OS error its source (a chain prints each once).
    assert_eq!(err.to_string(), "/nonexistent/robot.toml");
    assert!(std::error::Error::source(&err).is_some());
}

#[test]
fn validate_rejects_in_code_robots() {
    let mut robot = presets::hyperion();
    robot.compute.cpus = 0;
    assert!(robot
        .validate()
        .unwrap_err()
        .to_string()
        .contains("compute.cpus"));
    let mut robot = presets::hyperion();
    robot.compute.beta_ms = -200.0;
    assert!(robot
        .validate()
        .unwrap_err()
        .to_string()
        .contains("must be > 0 ms"));
}

#[test]
fn acuity_model_is_reported_beside_eq12_and_shrinks_with_noise_and_resolution() {
    use parallax_design::acuity;
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    let default = evaluate(&loader.build().unwrap());
    // Without a measured sigma the matcher's fitted sigma is used.
    assert_eq!(
        default.disparity_noise_px,
        acuity::FITTED_DISPARITY_NOISE_PX
    );
    assert!((default.y_max_acuity_m - default.y_max_noise_m).abs() < 1e-12);
    assert!(default.y_max_acuity_m <= default.known_range_acuity_m + 1e-9);
    // The paper's open question: at 80 columns eq. 12 promises 2.9 m, but the map runs out
    // of points per cell first; the acuity model predicts less.
    loader.set("camera.columns=80").unwrap();
    loader.set("camera.rows=60").unwrap();
    loader.set("camera.fov_deg=62.6").unwrap();
    let low = evaluate(&loader.build().unwrap());
    assert!((low.y_max_m - 2.9).abs() < 0.05, "{}", low.y_max_m);
    assert!(
        low.y_max_acuity_m < low.y_max_m,
        "{} vs {}",
        low.y_max_acuity_m,
        low.y_max_m
    );
    // More noise never lengthens the range.
    loader.set("camera.disparity_noise_px=3").unwrap();
    let noisy = evaluate(&loader.build().unwrap());
    assert!(noisy.y_max_acuity_m <= low.y_max_acuity_m);
    assert!(noisy.disparity_effective_px > low.disparity_effective_px);
}

#[test]
fn unterminated_value_names_its_line_and_key() {
    let text = "[robot]\nvelocity_m_s = 0.3\nwidth_m = [1.75\n";
    let err = RobotLoader::from_toml_str(text, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("bad.toml:"), "{err}");
    assert!(err.contains("key `robot.width_m` from line 3"), "{err}");
}

/// A new clock over a robot that gives `power_w` holds χ (eq. 16), so the power scales with
/// the clock (eq. 15), and says so (issue #19 item 3); giving the power too holds the power.
#[test]
fn a_new_clock_scales_power_through_chi() {
    let (robot, warnings) = load_robot(None, "hyperion", &[], &["compute.clock_mhz=200"]).unwrap();
    let base = presets::hyperion();
    let chi = base.compute.chi_w_ns();
    assert!((robot.compute.chi_w_ns() - chi).abs() < 1e-9, "chi held");
    let report = evaluate(&robot);
    assert!(
        (report.power_cpu_w - chi / 5.0).abs() < 1e-9,
        "P = chi / T_clk at 200 MHz"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("chi") && w.contains("scales with the clock")),
        "{warnings:?}"
    );
    let (robot, _) = load_robot(
        None,
        "hyperion",
        &[],
        &["compute.clock_mhz=200", "compute.power_w=21"],
    )
    .unwrap();
    assert!(
        (evaluate(&robot).power_cpu_w - 21.0).abs() < 1e-9,
        "power held when given"
    );
}
