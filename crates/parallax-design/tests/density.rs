//! The matcher's measured density (`camera.disparity_density`, written by `parallax fit`)
//! sets the acuity model's ρ: a denser matcher knows the terrain farther; a profile without it
//! keeps the fitted ρ; a bad value is an error naming the key; profiles compare side by side.

use std::path::Path;

use parallax_design::{
    acuity, evaluate, evaluate_alternatives, format_comparison, load_alternatives, load_robot,
    RobotLoader,
};

/// A profile as `parallax fit` writes it: `[compute]`, optionally `[camera]`, and `[fit]`.
fn profile(alpha: f64, density: Option<&str>, algorithm: Option<&str>) -> String {
    let mut text =
        format!("[compute]\nalpha_ms_per_ns = {alpha}\nbeta_ms = 1.0\nreference_columns = 320\n");
    if let Some(d) = density {
        text.push_str(&format!("\n[camera]\ndisparity_density = {d}\n"));
    }
    text.push_str("\n[fit]\nstage = \"stereo\"\n");
    if let Some(a) = algorithm {
        text.push_str(&format!("algorithm = \"{a}\"\n"));
    }
    text
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn report_with(text: &str) -> parallax_design::DesignReport {
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    loader.merge_profile_str(text, "p.toml").unwrap();
    evaluate(&loader.build().unwrap())
}

#[test]
fn a_profile_without_density_keeps_the_fitted_rho_and_todays_ranges() {
    let plain = evaluate(
        &RobotLoader::from_preset("hyperion")
            .unwrap()
            .build()
            .unwrap(),
    );
    let with_profile = report_with(&profile(20.0, None, Some("bm")));
    for r in [&plain, &with_profile] {
        assert_eq!(r.disparity_density, None);
        assert_eq!(r.point_density, acuity::FITTED_POINT_DENSITY);
        let today = acuity::known_range_m(
            r.columns,
            r.fov_deg,
            acuity::DESIGN_MAP_CELL_M,
            1.44,
            acuity::DESIGN_MIN_POINTS,
        );
        assert_eq!(r.known_range_acuity_m, today);
    }
    // the ranges do not depend on the compute profile
    assert_eq!(
        plain.known_range_acuity_m,
        with_profile.known_range_acuity_m
    );
    assert_eq!(plain.y_max_acuity_m, with_profile.y_max_acuity_m);
}

#[test]
fn a_denser_matcher_knows_the_terrain_farther_and_detects_farther() {
    let sparse = report_with(&profile(20.0, Some("0.45"), Some("bm")));
    let dense = report_with(&profile(60.0, Some("0.95"), Some("sgm")));
    assert_eq!(sparse.disparity_density, Some(0.45));
    assert!(dense.point_density > sparse.point_density);
    assert!(
        dense.known_range_acuity_m > sparse.known_range_acuity_m,
        "{} <= {}",
        dense.known_range_acuity_m,
        sparse.known_range_acuity_m
    );
    assert!(dense.y_max_acuity_m > sparse.y_max_acuity_m);
    // and costs response distance when it is slower
    assert!(dense.d_response_m > sparse.d_response_m);
    // eq. 12 knows nothing of density
    assert_eq!(dense.y_max_m, sparse.y_max_m);
    // at the density ρ was fitted at, the fitted ρ
    let at_fit = report_with(&profile(
        20.0,
        Some(&acuity::FITTED_MATCHER_DENSITY.to_string()),
        None,
    ));
    assert!((at_fit.point_density - acuity::FITTED_POINT_DENSITY).abs() < 1e-12);
}

#[test]
fn a_bad_density_is_an_error_naming_the_key_and_the_file() {
    for bad in ["1.5", "0", "-0.2", "\"dense\"", "nan"] {
        let text = profile(20.0, Some(bad), None);
        let mut loader = RobotLoader::from_preset("hyperion").unwrap();
        let err = loader
            .merge_profile_str(&text, "bad.toml")
            .and_then(|()| loader.build().map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("camera.disparity_density") && err.contains("bad.toml"),
            "{bad}: {err}"
        );
    }
    let mut loader = RobotLoader::from_preset("hyperion").unwrap();
    let err = loader
        .set("camera.disparity_density=2")
        .unwrap_err()
        .to_string();
    assert!(err.contains("camera.disparity_density"), "{err}");
}

#[test]
fn profiles_compare_side_by_side_labelled_by_their_algorithm() {
    let dir = tempfile::tempdir().unwrap();
    let bm = write(
        dir.path(),
        "bm.toml",
        &profile(20.0, Some("0.48"), Some("bm")),
    );
    let sgm = write(
        dir.path(),
        "sgm.toml",
        &profile(60.0, Some("0.95"), Some("sgm")),
    );
    let plain = write(dir.path(), "mine.toml", &profile(30.0, None, None));
    let (alternatives, _) =
        load_alternatives(None, "hyperion", &[bm.as_path()], &[&sgm, &plain], &[]).unwrap();
    let labels: Vec<&str> = alternatives.iter().map(|a| a.label.as_str()).collect();
    assert_eq!(labels, ["bm", "sgm", "mine"]);
    // the compared profile is merged after the base one: it wins where it speaks ...
    assert_eq!(alternatives[1].robot.camera.disparity_density, Some(0.95));
    // ... and the base's density stays where it does not
    assert_eq!(alternatives[2].robot.camera.disparity_density, Some(0.48));
    // each alternative is what load_robot gives for the same layers
    let (direct, _) = load_robot(None, "hyperion", &[bm.as_path(), sgm.as_path()], &[]).unwrap();
    assert_eq!(alternatives[1].robot, direct);
    let reports = evaluate_alternatives(&alternatives);
    assert!(reports[1].report.known_range_acuity_m > reports[0].report.known_range_acuity_m);
    let text = format_comparison(&reports);
    assert!(text.contains("sgm vs bm"), "{text}");
    assert!(text.contains("48.0 %") && text.contains("95.0 %"), "{text}");
}

#[test]
fn a_profile_written_by_fit_carries_the_density_into_the_design() {
    use parallax_bench::{
        fit_all, AlphaBetaMode, BenchReport, ClockedReport, ComputeProfile, DensityResult,
        MachineInfo, StageResult,
    };
    let report = |mhz: f64, ms: f64| BenchReport {
        machine: MachineInfo {
            cpu_model: "test".into(),
            logical_cores: 1,
            clock_mhz: Some(mhz),
            clock_period_ns: None,
            clock_source: "test".into(),
            tsc_mhz: None,
            os: "test".into(),
            parallax_version: "test".into(),
            git_commit: None,
        },
        runs: 1,
        threads: 1,
        input: None,
        results: vec![StageResult {
            size: "320x240".into(),
            columns: 320,
            rows: 240,
            stage: "disparity".into(),
            min_ms: ms,
            median_ms: ms,
            max_ms: ms,
            min_cycles: None,
        }],
        algorithm: Some("sgm".into()),
        density: vec![DensityResult {
            size: "320x240".into(),
            columns: 320,
            rows: 240,
            valid_fraction: 0.9,
        }],
    };
    let inputs: Vec<ClockedReport> = [(1000.0, 12.0), (2000.0, 7.0)]
        .iter()
        .map(|&(mhz, ms)| ClockedReport::new(format!("{mhz}.json").into(), report(mhz, ms), None))
        .collect::<Result<_, _>>()
        .unwrap();
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    let text = ComputeProfile::from_fit(&fit, None, None)
        .unwrap()
        .to_toml()
        .unwrap();
    let designed = report_with(&text);
    assert_eq!(designed.disparity_density, Some(0.9));
    assert!(
        (designed.point_density - acuity::point_density_from_valid_fraction(0.9)).abs() < 1e-12
    );
}
