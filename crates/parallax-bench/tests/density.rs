//! The matcher's density travels from the result files through the fit into the profile's
//! `[camera] disparity_density` (the acuity model's ρ), labelled with the algorithm.

mod common;

use common::{clocked, paper_sizes, report, Law};
use parallax_bench::{
    fit_all, AlphaBetaMode, BenchReport, ComputeProfile, DensityResult, ImageSize,
};

const LAWS: [Law; 1] = [Law {
    stage: "disparity",
    alpha_ms_per_ns: 10.0,
    beta_ms: 1.0,
    exponent: 1.2,
}];

fn with_density(clock_mhz: f64, algorithm: Option<&str>, fraction: f64) -> BenchReport {
    let sizes = paper_sizes();
    let mut r = report(clock_mhz, &sizes, &LAWS, |_| 0.0);
    r.algorithm = algorithm.map(str::to_string);
    r.density = sizes
        .iter()
        .enumerate()
        .map(|(i, s)| DensityResult {
            size: s.to_string(),
            columns: s.width,
            rows: s.height,
            // a different fraction per size, so the profile must pick the reference size's
            valid_fraction: fraction - 0.05 * i as f64,
        })
        .collect();
    r
}

/// The profile a fit writes, as text and parsed.
fn profile_of(fit: &parallax_bench::FitReport) -> (String, toml::Table) {
    let text = ComputeProfile::from_fit(fit, None, None)
        .unwrap()
        .to_toml()
        .unwrap();
    let table = text.parse().unwrap();
    (text, table)
}

#[test]
fn the_profile_carries_the_mean_density_at_the_reference_size_and_the_algorithm() {
    let inputs = vec![
        clocked("a.json", with_density(1000.0, Some("sgm"), 0.9)),
        clocked("b.json", with_density(2000.0, Some("sgm"), 0.8)),
    ];
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    assert_eq!(fit.algorithm.as_deref(), Some("sgm"));
    assert_eq!(fit.density.len(), paper_sizes().len());
    let profile = ComputeProfile::from_fit(&fit, None, None).unwrap();
    let reference = ImageSize::new(320, 240);
    let index = paper_sizes().iter().position(|s| *s == reference).unwrap();
    let expected = 0.85 - 0.05 * index as f64;
    let table: toml::Table = profile.to_toml().unwrap().parse().unwrap();
    let density = table["camera"]["disparity_density"].as_float().unwrap();
    assert!((density - expected).abs() < 1e-4, "{density} vs {expected}");
    assert_eq!(table["fit"]["algorithm"].as_str(), Some("sgm"));
    // the fitted exponent travels, so design scales α, β to other sizes by it (not eq. 8's 1)
    let k = table["compute"]["scaling_exponent"].as_float().unwrap();
    assert!((k - 1.2).abs() < 1e-3, "{k}");
    // the reference map's rows travel too, so a non-4:3 reference scales right (eq. 8)
    assert_eq!(table["compute"]["reference_rows"].as_integer(), Some(240));
    assert!(table["fit"]["valid_fraction"]["640x480"]
        .as_float()
        .is_some());
}

#[test]
fn results_without_density_give_todays_profile_without_a_camera_section() {
    let sizes = paper_sizes();
    let inputs = vec![
        clocked("a.json", report(1000.0, &sizes, &LAWS, |_| 0.0)),
        clocked("b.json", report(2000.0, &sizes, &LAWS, |_| 0.0)),
    ];
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    assert!(fit.density.is_empty() && fit.algorithm.is_none());
    let (text, table) = profile_of(&fit);
    assert!(!table.contains_key("camera"), "{text}");
    assert!(!table["fit"].as_table().unwrap().contains_key("algorithm"));
}

#[test]
fn files_of_two_algorithms_do_not_make_one_fit() {
    let inputs = vec![
        clocked("bm.json", with_density(1000.0, Some("bm"), 0.5)),
        clocked("sgm.json", with_density(2000.0, Some("sgm"), 0.9)),
    ];
    let err = fit_all(&inputs, AlphaBetaMode::LeastSquares, None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("sgm.json") && err.contains("`bm`") && err.contains("`sgm`"),
        "{err}"
    );
}

#[test]
fn a_size_one_file_lacks_gets_no_density() {
    let mut partial = with_density(2000.0, Some("bm"), 0.6);
    partial.density.retain(|d| d.size != "320x240");
    let inputs = vec![
        clocked("a.json", with_density(1000.0, Some("bm"), 0.6)),
        clocked("b.json", partial),
    ];
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    assert!(fit.density.iter().all(|d| d.size != "320x240"));
    let table: toml::Table = ComputeProfile::from_fit(&fit, None, None)
        .unwrap()
        .to_toml()
        .unwrap()
        .parse()
        .unwrap();
    assert!(!table.contains_key("camera"));
}

#[test]
fn a_matcher_that_found_nothing_leaves_the_density_out_of_the_profile() {
    // `design` refuses a density of 0 (no rho); the profile must stay loadable.
    let mut empty = with_density(1000.0, Some("bm"), 0.9);
    for d in &mut empty.density {
        d.valid_fraction = 0.000_01;
    }
    let mut also_empty = with_density(2000.0, Some("bm"), 0.9);
    also_empty.density.clone_from(&empty.density);
    let inputs = vec![clocked("a.json", empty), clocked("b.json", also_empty)];
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    let (text, table) = profile_of(&fit);
    assert!(!table.contains_key("camera"), "{text}");
}
