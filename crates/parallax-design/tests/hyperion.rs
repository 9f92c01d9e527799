//! Every Hyperion number of SPEC.md, to the paper's rounding.

use parallax_bench::stats::least_squares;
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

/// One row of Table 2.
struct Table2Row {
    clock_mhz: f64,
    /// T_clk as the paper prints it, ns.
    clock_period_ns: f64,
    /// (cycles, ms) of pre-processing, disparity and point cloud.
    stages: [(u64, f64); 3],
    /// (cycles, ms) of the total.
    total: (u64, f64),
}

const TABLE2: [Table2Row; 2] = [
    Table2Row {
        clock_mhz: 700.0,
        clock_period_ns: 1.43,
        stages: [(3_522_037, 5.0), (32_097_136, 45.9), (18_949_254, 27.1)],
        total: (54_568_427, 78.0),
    },
    Table2Row {
        clock_mhz: 1000.0,
        clock_period_ns: 1.00,
        stages: [(4_357_789, 4.4), (32_862_091, 32.9), (19_393_974, 19.4)],
        total: (56_613_854, 56.7),
    },
];

#[test]
fn table2_cycles_at_the_clock_period_give_the_stage_times() {
    for row in TABLE2 {
        let mhz = row.clock_mhz;
        let (stages, (total_cycles, total_ms)) = (row.stages, row.total);
        let t_ns = eq::clock_period_ns(mhz);
        assert_eq!(round(t_ns, 2), row.clock_period_ns, "{mhz} MHz");
        let ms = |cycles: u64| cycles as f64 * t_ns / 1e6;
        for (cycles, stage_ms) in stages {
            assert_eq!(round(ms(cycles), 1), stage_ms, "{mhz} MHz, {cycles} cycles");
        }
        assert_eq!(stages.iter().map(|s| s.0).sum::<u64>(), total_cycles);
        // The paper's total is the sum of its rounded stage times; the cycle count agrees
        // to that rounding (77.95 ms and 56.61 ms).
        assert!((ms(total_cycles) - total_ms).abs() < 0.1, "{mhz} MHz");
    }
}

#[test]
fn table2_fits_eq17_alpha_beta() {
    // The fit is parallax-bench's (the one least-squares line of the project).
    let line = least_squares(&[(1.43, 78.0), (1.00, 56.7)]).unwrap();
    let (alpha, beta) = (line.slope, line.intercept);
    assert_eq!(round(alpha, 2), eq::PAPER_ALPHA_MS_PER_NS);
    assert_eq!(round(beta, 2), eq::PAPER_BETA_MS);
}

#[test]
fn fit_needs_two_clock_speeds() {
    assert!(least_squares(&[(1.0, 56.7)]).is_none());
    assert!(least_squares(&[(1.0, 56.7), (1.0, 57.0)]).is_none());
    assert!(least_squares(&[]).is_none());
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
    // χ = P_cpu · T_clk, by hand: 9.8 W · 1.25 ns; 19.5 W · (1000 / 866) ns; 21 W · 2 ns.
    for (mhz, watts, chi_by_hand) in [
        (800.0, 9.8, 12.25),
        (866.0, 19.5, 22.517_321),
        (500.0, 21.0, 42.0),
    ] {
        let chi = eq::power_coefficient_w_ns(watts, eq::clock_period_ns(mhz));
        assert!((chi - chi_by_hand).abs() < 1e-6, "{mhz} MHz: χ = {chi}");
    }
    // Eq. 14-16, P_computing = χ N / T_clk, against values worked by hand.
    for (chi, cpus, mhz, watts_by_hand) in [
        (42.0, 1, 500.0, 21.0),       // Hyperion's board
        (42.0, 4, 500.0, 84.0),       // four of them
        (42.0, 2, 1000.0, 84.0),      // two at twice the clock
        (12.25, 3, 800.0, 29.4),      // three 800 MHz Mobile PIIIs
        (12.25, 1, 400.0, 4.9),       // one clocked down to 400 MHz
        (22.517_321, 2, 866.0, 39.0), // two 866 MHz Mobile PIIIs
    ] {
        let p = eq::computing_power_w(chi, cpus, eq::clock_period_ns(mhz));
        assert!(
            (p - watts_by_hand).abs() < 1e-5,
            "χ {chi}, N {cpus}, {mhz} MHz: {p} W"
        );
    }
    // The same through the design report: Hyperion's χ = 42 W·ns on two CPUs at 1 GHz.
    let r = hyperion_with(&[
        "compute.chi_w_ns=42",
        "compute.clock_mhz=1000",
        "compute.cpus=2",
    ]);
    assert!((r.power_cpu_w - 42.0).abs() < 1e-9, "{}", r.power_cpu_w);
    assert!((r.power_w - 84.0).abs() < 1e-9, "{}", r.power_w);
}

#[test]
fn rig_constants_are_the_case_study_values() {
    // SPEC: H = 1.44 m, b = 0.20 m (the preset is built from these; the preset file is
    // checked against the preset below).
    assert_eq!(presets::HYPERION_CAMERA_HEIGHT_M, 1.44);
    assert_eq!(presets::HYPERION_BASELINE_M, 0.20);
    // The stated field of view is eq. 20 (eq. 9, D_response = 0) at the paper's rounding.
    let r = evaluate(&presets::hyperion());
    assert_eq!(
        round(r.fov_min_width_static_deg, 1),
        presets::HYPERION_FOV_DEG
    );
    let by_hand = 2.0 * (1.75f64 / (2.0 * 1.44)).atan().to_degrees();
    assert!((r.fov_min_width_static_deg - by_hand).abs() < 1e-9);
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

/// #19 item 11: the response block's values stand in one column whatever the CPU count
/// and terrain factor.
#[test]
fn response_values_stay_in_their_column() {
    let mut robot = parallax_design::presets::hyperion();
    robot.compute.cpus = 12;
    robot.compute.terrain_factor = 1.133;
    let text = parallax_design::report::format_report(&robot, &parallax_design::evaluate(&robot));
    let ends: Vec<usize> = text
        .lines()
        .skip_while(|l| !l.starts_with("Response distance"))
        .take_while(|l| !l.is_empty())
        .filter(|l| l.contains("T_stereo") || l.contains("T_response") || l.contains("D_response"))
        .filter_map(|l| l.find(" ms").or_else(|| l.find(" cm")))
        .collect();
    assert_eq!(ends.len(), 4, "{text}");
    assert!(ends.windows(2).all(|w| w[0] == w[1]), "{ends:?}\n{text}");
}
