//! The shipped CPU catalog, the sweep and its Pareto front (the plots are
//! `parallax-lab`'s: `crates/parallax-lab/tests/design_plots.rs`).

use parallax_design::presets;
use parallax_design::sweep::{sweep, Catalog, SweepLimits, SweepSpace};

const CATALOG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/catalog/cpus.toml");

/// The error and its causes joined by `: `, as the CLI prints them.
fn chain(e: &dyn std::error::Error) -> String {
    std::iter::successors(Some(e), |e| e.source())
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(": ")
}

fn catalog() -> Catalog {
    Catalog::from_file(std::path::Path::new(CATALOG)).unwrap()
}

#[test]
fn shipped_catalog_is_complete_and_sourced() {
    let catalog = catalog();
    assert!(catalog.cpus.len() >= 6);
    for entry in &catalog.cpus {
        assert!(
            !entry.source.trim().is_empty(),
            "{} has no source",
            entry.name
        );
        assert!(
            entry.power_w.is_some() != entry.chi_w_ns.is_some(),
            "{}",
            entry.name
        );
    }
    let hyperion = catalog.cpus.iter().find(|c| c.clock_mhz == 500.0).unwrap();
    assert_eq!((hyperion.alpha_ms_per_ns, hyperion.beta_ms), (49.53, 7.17));
    assert_eq!(hyperion.power_w, Some(21.0));
}

#[test]
fn sweep_ranks_by_power_and_front_is_not_dominated() {
    let limits = SweepLimits {
        max_d_response_m: Some(0.05),
        max_power_w: Some(60.0),
    };
    let space = SweepSpace::default();
    let result = sweep(&presets::hyperion(), &catalog(), CATALOG, &space, &limits).unwrap();
    assert_eq!(result.configurations.len(), catalog().cpus.len() * 4 * 8);
    assert!(result.feasible_count > 0);
    let feasible: Vec<_> = result
        .configurations
        .iter()
        .filter(|p| p.feasible)
        .collect();
    assert_eq!(feasible.len(), result.feasible_count);
    assert!(feasible.windows(2).all(|w| w[0].power_w <= w[1].power_w));
    for p in &feasible {
        assert!(p.power_w <= 60.0 && p.d_response_m <= 0.05);
    }
    for p in result.configurations.iter().filter(|p| !p.feasible) {
        assert!(!p.rejected_because.is_empty());
    }
    assert!(!result.pareto_front.is_empty());
    for f in &result.pareto_front {
        let dominated = feasible.iter().any(|p| {
            p.power_w <= f.power_w
                && p.d_response_m <= f.d_response_m
                && p.y_max_m >= f.y_max_m
                && (p.power_w < f.power_w
                    || p.d_response_m < f.d_response_m
                    || p.y_max_m > f.y_max_m)
        });
        assert!(!dominated, "{f:?}");
    }
    // range is an objective: the longest-range feasible point is on the front
    let best_range = feasible.iter().map(|p| p.y_max_m).fold(0.0, f64::max);
    assert!(result.pareto_front.iter().any(|f| f.y_max_m == best_range));
    // every modern board's rows say their alpha/beta are assumed
    assert!(result
        .configurations
        .iter()
        .filter(|p| p.cpu.starts_with("Raspberry"))
        .all(|p| p.assumed));
    assert!(result
        .configurations
        .iter()
        .filter(|p| p.cpu.contains("Hyperion"))
        .all(|p| !p.assumed));
}

#[test]
fn front_of_paper_cpus_trades_power_for_response() {
    // Only the paper's Mobile Pentium IIIs, 320x240: more CPUs cost power and cut D_response
    // (T_network 46 ms < T_stereo), so the front has more than one point.
    let mut paper = catalog();
    paper
        .cpus
        .retain(|c| c.name.starts_with("Mobile Pentium III"));
    let space = SweepSpace {
        columns: vec![320],
        max_cpus: 8,
    };
    let result = sweep(
        &presets::hyperion(),
        &paper,
        CATALOG,
        &space,
        &SweepLimits::default(),
    )
    .unwrap();
    assert!(result.pareto_front.len() > 1);
    // at one image size y_max is the same for all, so the front is the power / D_response trade
    assert!(result
        .pareto_front
        .windows(2)
        .all(|w| w[0].power_w < w[1].power_w && w[0].d_response_m > w[1].d_response_m));
}

#[test]
fn bad_catalogs_are_reported() {
    let err = Catalog::from_toml_str("[[cpu]]\nname = \"x\"\nclock_mhz = \"fast\"\n", "c.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("c.toml:3:"), "{err}");
    let text = "[[cpu]]\nname = \"zero\"\nclock_mhz = 0\nalpha_ms_per_ns = 1\nbeta_ms = 1\n\
                reference_columns = 320\npower_w = 5\nsource = \"test\"\n";
    let catalog = Catalog::from_toml_str(text, "c.toml").unwrap();
    let err = sweep(
        &presets::hyperion(),
        &catalog,
        "c.toml",
        &SweepSpace::default(),
        &SweepLimits::default(),
    )
    .unwrap_err();
    // The entry is named by the error, the refused key by its cause.
    assert_eq!(err.to_string(), "c.toml: catalog entry `zero`");
    let err = chain(&err);
    assert!(
        err.starts_with("c.toml: catalog entry `zero`: `compute.clock_mhz`"),
        "{err}"
    );
    assert!(Catalog::from_toml_str("cpu = []\n", "c.toml").is_err());
}

#[test]
fn a_sweep_too_large_or_empty_is_an_error_before_any_work() {
    use parallax_design::sweep::MAX_CONFIGURATIONS;
    let robot = presets::hyperion();
    let cat = catalog();
    let limits = SweepLimits::default();
    let run = |columns: Vec<u32>, max_cpus: u32| {
        sweep(
            &robot,
            &cat,
            CATALOG,
            &SweepSpace { columns, max_cpus },
            &limits,
        )
        .map(|_| ())
        .unwrap_err()
        .to_string()
    };
    let err = run(vec![320], 0);
    assert!(err.contains("max_cpus = 0"), "{err}");
    let err = run(vec![320], 1_000_000_000);
    assert!(
        err.contains("max_cpus = 1000000000") && !err.contains("--"),
        "{err}"
    );
    assert!(run(vec![], 8).contains("(columns)"));
    // Within the per-value ranges but too many combinations together.
    let widths: Vec<u32> = (1..=2000).collect();
    let err = run(widths, 4096);
    assert!(
        err.contains("configurations") && err.contains(&MAX_CONFIGURATIONS.to_string()),
        "{err}"
    );
    // Right at the default the sweep runs.
    assert!(sweep(&robot, &cat, CATALOG, &SweepSpace::default(), &limits).is_ok());
}
