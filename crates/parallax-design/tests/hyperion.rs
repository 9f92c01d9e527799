//! Every Hyperion number of SPEC.md, to the paper's rounding.

use parallax_design::equations as eq;
use parallax_design::{evaluate, presets, RobotLoader};

fn round(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}

fn hyperion_with(sets: &[&str]) -> parallax_design::DesignReport {
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    for set in sets {
        loader.set(set).unwrap();
    }
    evaluate(&loader.build().unwrap())
}

#[test]
fn table2_stage_times_sum_to_total() {
    assert_eq!(round(5.0 + 45.9 + 27.1, 1), 78.0);
    assert_eq!(round(4.4 + 32.9 + 19.4, 1), 56.7);
}

#[test]
fn table2_fits_eq17_alpha_beta() {
    let (alpha, beta) = eq::fit_alpha_beta(&[(1.43, 78.0), (1.00, 56.7)]).unwrap();
    assert_eq!(round(alpha, 2), eq::PAPER_ALPHA_MS_PER_NS);
    assert_eq!(round(beta, 2), eq::PAPER_BETA_MS);
}

#[test]
fn fit_needs_two_clock_speeds() {
    assert!(eq::fit_alpha_beta(&[(1.0, 56.7)]).is_none());
    assert!(eq::fit_alpha_beta(&[(1.0, 56.7), (1.0, 57.0)]).is_none());
    assert!(eq::fit_alpha_beta(&[]).is_none());
}

#[test]
fn table3_rows() {
    // (columns, rows, map bytes, alpha, beta, T_network)
    let table3 = [
        (80, 60, 9_600, 3.10, 0.45, 3.0),
        (160, 120, 38_400, 12.38, 1.79, 12.0),
        (320, 240, 153_600, 49.53, 7.17, 46.0),
    ];
    for (columns, rows, bytes, alpha, beta, network) in table3 {
        let r = hyperion_with(&[
            &format!("camera.columns={columns}"),
            &format!("camera.rows={rows}"),
        ]);
        assert_eq!(r.disparity_map_bytes, bytes, "{columns} columns");
        assert_eq!(round(r.alpha_ms_per_ns, 2), alpha, "{columns} columns");
        assert_eq!(round(r.beta_ms, 2), beta, "{columns} columns");
        assert_eq!(round(r.network_ms, 0), network, "{columns} columns");
    }
}

#[test]
fn eq19_and_eq20_fields_of_view() {
    let r = evaluate(&presets::hyperion());
    assert_eq!(round(r.fov_min_maneuver_deg, 1), 100.5);
    assert_eq!(round(r.fov_min_width_static_deg, 1), 62.6);
    // Pointed cameras: the static eq. 9 value is the one used (paper eq. 20).
    assert_eq!(round(r.fov_deg, 1), 62.6);
    assert!(r.meets_fov);
}

#[test]
fn y_max_at_80_columns() {
    // SPEC: h = 0.1 m, Γ = 62.6° → d_max = 3.24 m slant, y_max = 2.9 m, well past 1.5 m.
    let r = hyperion_with(&["camera.columns=80", "camera.rows=60", "camera.fov_deg=62.6"]);
    assert_eq!(r.h_resolve_m, 0.1);
    assert_eq!(round(r.d_max_m, 2), 3.24);
    assert_eq!(round(r.y_max_m, 1), 2.9);
    assert_eq!(round(r.y_max_required_m, 2), 1.5);
    assert!(r.meets_y_max);
    // With the unrounded eq. 9 field of view the slant range differs by < 1 cm.
    let exact = hyperion_with(&["camera.columns=80", "camera.rows=60"]);
    assert!((exact.d_max_m - 3.24).abs() < 0.01);
    assert_eq!(round(exact.y_max_m, 1), 2.9);
}

#[test]
fn d_response_at_500_mhz_320x240() {
    let r = evaluate(&presets::hyperion());
    assert_eq!(round(r.t_stereo_ms, 1), 106.2);
    assert_eq!(round(r.d_response_m * 100.0, 1), 3.2);
    assert_eq!(r.power_w, 21.0);
    assert_eq!(r.chi_w_ns, 42.0);
    assert_eq!(r.kinematic, Some(true));
}

#[test]
fn t_stereo_80x60() {
    let at_500 = hyperion_with(&["camera.columns=80", "camera.rows=60"]);
    assert_eq!(round(at_500.t_stereo_ms, 1), 6.6);
    let at_200 = hyperion_with(&[
        "camera.columns=80",
        "camera.rows=60",
        "compute.clock_mhz=200",
    ]);
    assert_eq!(round(at_200.t_stereo_ms, 1), 15.9);
    let eq18 = hyperion_with(&[
        "camera.columns=80",
        "camera.rows=60",
        "compute.clock_mhz=200",
        "compute.terrain_factor=3",
    ]);
    assert_eq!(round(eq18.t_response_ms, 1), 47.8);
}

#[test]
fn power_examples_of_section_6_3() {
    // χ = P · T_clk, and eq. 15 gives the power back at that clock.
    for (mhz, watts) in [(800.0, 9.8), (866.0, 19.5), (500.0, 21.0)] {
        let t_ns = eq::clock_period_ns(mhz);
        let chi = eq::power_coefficient_w_ns(watts, t_ns);
        assert!((eq::cpu_power_w(chi, t_ns) - watts).abs() < 1e-9);
    }
    assert_eq!(
        round(
            eq::power_coefficient_w_ns(9.8, eq::clock_period_ns(800.0)),
            2
        ),
        12.25
    );
}

#[test]
fn preset_file_is_the_builtin_preset() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/presets/hyperion.toml");
    let from_file = RobotLoader::from_file(std::path::Path::new(path))
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(from_file, presets::hyperion());
}
