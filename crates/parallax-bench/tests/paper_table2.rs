//! The paper's Table 2 (two Mobile Pentium III laptops at 700 MHz and 1 GHz) as result
//! fixtures: the fit must give eq. 17, α = 49.53 ms/ns and β = 7.17 ms.

mod common;

use parallax_bench::{
    fit_all, table2, AlphaBetaMode, BenchReport, ClockedReport, ComputeProfile, FitReport,
    STAGE_TOTAL,
};

fn paper_fit() -> (Vec<ClockedReport>, FitReport) {
    let inputs: Vec<ClockedReport> = ["paper_table2_700mhz.json", "paper_table2_1ghz.json"]
        .iter()
        .map(|name| {
            let path = common::fixture(name);
            let report = BenchReport::load(&path).unwrap();
            ClockedReport::new(path, report, None).unwrap()
        })
        .collect();
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    (inputs, fit)
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

#[test]
fn total_fits_eq17() {
    let (_, fit) = paper_fit();
    let total = fit
        .fits
        .iter()
        .find(|f| f.stage == STAGE_TOTAL && f.size == "320x240")
        .unwrap();
    assert_eq!(round2(total.alpha_ms_per_ns), 49.53);
    assert_eq!(round2(total.beta_ms), 7.17);
    assert!(total.residual_ms < 1e-9, "two points fit exactly");
    assert_eq!(total.points, 2);
    // Each stage is fitted too: disparity (45.9 − 32.9) / (1.43 − 1.00) ms/ns.
    let disparity = fit.fits.iter().find(|f| f.stage == "disparity").unwrap();
    assert!((disparity.alpha_ms_per_ns - 13.0 / 0.43).abs() < 1e-9);
    // Stage α's add up to the total's.
    let sum: f64 = fit
        .fits
        .iter()
        .filter(|f| f.stage != STAGE_TOTAL)
        .map(|f| f.alpha_ms_per_ns)
        .sum();
    assert!((sum - total.alpha_ms_per_ns).abs() < 1e-9);
}

#[test]
fn one_size_gives_no_scaling_and_no_terrain_factor() {
    let (_, fit) = paper_fit();
    assert!(fit.scaling.is_empty());
    assert!(fit.terrain_factor.is_none());
    assert!(fit.notes.iter().any(|n| n.contains("two or more sizes")));
}

#[test]
fn profile_carries_eq17() {
    let (_, fit) = paper_fit();
    let profile = ComputeProfile::from_fit(&fit, None, None).unwrap();
    let text = profile.to_toml().unwrap();
    let table: toml::Table = text.parse().unwrap();
    let compute = table["compute"].as_table().unwrap();
    assert_eq!(
        round2(compute["alpha_ms_per_ns"].as_float().unwrap()),
        49.53
    );
    assert_eq!(round2(compute["beta_ms"].as_float().unwrap()), 7.17);
    assert_eq!(compute["reference_columns"].as_integer(), Some(320));
    assert!(!compute.contains_key("terrain_factor"));
    assert_eq!(table["fit"]["stage"].as_str(), Some("total"));
}

#[test]
fn table2_layout_shows_the_papers_cycles() {
    let (inputs, _) = paper_fit();
    let reports: Vec<&BenchReport> = inputs.iter().map(|i| &i.report).collect();
    let text = table2::render(&reports);
    for expected in [
        "generateDisparity",
        "54,568,427 cyc",
        "56,613,854 cyc",
        "32,097,136 cyc",
        "78.00 ms",
        "56.70 ms",
        "1.430 ns (700 MHz)",
    ] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
}
