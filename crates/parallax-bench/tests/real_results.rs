//! A real result file of this project's VM (`parallax bench stereo --runs 100`, 2600 MHz,
//! one thread) goes through validation and the one-clock fits.

mod common;

use parallax_bench::{
    fit_all, table2, AlphaBetaMode, BenchReport, ClockedReport, ComputeProfile, ImageSize,
    STAGE_STEREO, STAGE_TERRAIN,
};

fn vm_input() -> ClockedReport {
    let path = common::fixture("vm_xeon_2600mhz_1thread.json");
    let report = BenchReport::load(&path).unwrap();
    ClockedReport::new(path, report, None).unwrap()
}

#[test]
fn one_clock_alone_cannot_fit_alpha_beta() {
    let err = fit_all(&[vm_input()], AlphaBetaMode::LeastSquares, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("vm_xeon_2600mhz_1thread.json"), "{err}");
}

#[test]
fn scaling_and_terrain_factor_follow_from_the_table() {
    let input = vm_input();
    let fit = fit_all(
        std::slice::from_ref(&input),
        AlphaBetaMode::AssumeBetaZero,
        None,
    )
    .unwrap();
    assert_eq!(fit.scaling.len(), 6, "4 stages + stereo + total");
    for s in &fit.scaling {
        assert_eq!(s.sizes, 4);
        assert_eq!(s.holds_eq8, (s.exponent - 1.0).abs() <= s.tolerance);
    }
    // The terrain factor is the table's own ratio at 320x240.
    let size = ImageSize::new(320, 240);
    let stereo = input.report.min_ms(size, STAGE_STEREO).unwrap();
    let terrain = input.report.min_ms(size, STAGE_TERRAIN).unwrap();
    let tf = fit.terrain_factor.clone().unwrap();
    assert!((tf.factor - (stereo + terrain) / stereo).abs() < 1e-12);
    // The profile takes T_stereo at 320x240 as alpha * T_clk.
    let profile = ComputeProfile::from_fit(&fit, None, Some(input.report.machine.clone())).unwrap();
    assert_eq!(profile.stage, STAGE_STEREO);
    assert!((profile.alpha_ms_per_ns * input.clock_period_ns - stereo).abs() < 1e-9);
    let toml_text = profile.to_toml().unwrap();
    let table: toml::Table = toml_text.parse().unwrap();
    assert!(table["fit"]["method"]
        .as_str()
        .unwrap()
        .contains("beta assumed 0"));
    assert!(table["machine"]["cpu_model"].as_str().is_some());
    let text = table2::render(&[&input.report]);
    assert!(text.contains("terrain factor") && text.contains("640x480"));
}
