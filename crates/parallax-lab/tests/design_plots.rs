//! The design plots of `parallax sweep --plot DIR` (moved here from `parallax-design`).

use parallax_design::presets;
use parallax_design::sweep::{sweep, Catalog, SweepLimits, SweepSpace};
use parallax_lab::design_plots;

const CATALOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../parallax-design/catalog/cpus.toml"
);

#[test]
fn plots_are_written_as_png_and_svg() {
    let robot = presets::hyperion();
    let catalog = Catalog::from_file(std::path::Path::new(CATALOG)).unwrap();
    let result = sweep(
        &robot,
        &catalog,
        CATALOG,
        &SweepSpace::default(),
        &SweepLimits::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = design_plots::write_plots(&robot, Some(&result), dir.path()).unwrap();
    assert_eq!(files.len(), 6);
    for file in files {
        let bytes = std::fs::read(&file).unwrap();
        assert!(bytes.len() > 1000, "{} is tiny", file.display());
        if file.extension().is_some_and(|e| e == "png") {
            assert_eq!(&bytes[1..4], b"PNG");
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains("<svg"), "{}", file.display());
            if file.ends_with("power_vs_dresponse.svg") {
                assert!(text.contains("Pareto front"));
                assert!(
                    text.contains("assumed, not measured"),
                    "assumed CPUs are marked"
                );
            }
        }
    }
}

#[test]
fn figure6_data_matches_eq12() {
    let chart = design_plots::figure6(&presets::hyperion());
    let eighty = chart.lines.iter().find(|s| s.label == "80x60").unwrap();
    let at_0_1 = eighty
        .points
        .iter()
        .find(|p| (p.0 - 0.1).abs() < 1e-9)
        .unwrap();
    assert!((at_0_1.1 - 2.9).abs() < 0.05, "{at_0_1:?}");
}

#[test]
fn assumed_cpus_are_ringed_in_the_power_plot_and_measured_ones_are_not() {
    let robot = presets::hyperion();
    let catalog = Catalog::from_file(std::path::Path::new(CATALOG)).unwrap();
    let result = sweep(
        &robot,
        &catalog,
        CATALOG,
        &SweepSpace::default(),
        &SweepLimits::default(),
    )
    .unwrap();
    let chart = design_plots::power_vs_response(&result);
    let ringed = &chart.rings[0].points;
    let assumed = result.configurations.iter().filter(|c| c.assumed).count();
    assert!(assumed > 0 && assumed < result.configurations.len());
    assert_eq!(ringed.len(), assumed);
    let measured = result.configurations.iter().find(|c| !c.assumed).unwrap();
    let p = (measured.d_response_m * 100.0, measured.power_w);
    assert!(!ringed.contains(&p), "a measured CPU is not ringed");
}
