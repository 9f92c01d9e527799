//! Bad result files and impossible fits give errors that name the file.

mod common;

use std::path::PathBuf;

use common::{clocked, paper_sizes, report, Law};
use parallax_bench::{fit_all, fit_clock, AlphaBetaMode, BenchReport, ClockedReport, ImageSize};

fn laws() -> Vec<Law> {
    vec![Law {
        stage: "disparity",
        alpha_ms_per_ns: 20.0,
        beta_ms: 3.0,
        exponent: 1.0,
    }]
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn good_json() -> serde_json::Value {
    serde_json::to_value(report(1000.0, &paper_sizes(), &laws(), |_| 0.0)).unwrap()
}

fn load_err(value: serde_json::Value, name: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, name, &value.to_string());
    let e = BenchReport::load(&path).unwrap_err();
    let top = e.to_string();
    assert!(top.contains(name), "error does not name the file: {top}");
    // What a user reads: the message and its causes, each once (as the CLI prints them).
    let mut text = top;
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

#[test]
fn a_good_file_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "good.json", &good_json().to_string());
    assert_eq!(BenchReport::load(&path).unwrap().results.len(), 4);
}

#[test]
fn no_runs_is_rejected() {
    let mut v = good_json();
    v["runs"] = 0.into();
    assert!(load_err(v, "noruns.json").contains("runs"));
}

#[test]
fn no_results_is_rejected() {
    let mut v = good_json();
    v["results"] = serde_json::json!([]);
    assert!(load_err(v, "empty.json").contains("results"));
}

#[test]
fn missing_keys_and_bad_values_are_rejected() {
    let mut v = good_json();
    v.as_object_mut().unwrap().remove("results");
    assert!(load_err(v, "nokey.json").contains("results"));
    let mut v = good_json();
    v["results"][0]["min_ms"] = 1.0e6.into();
    assert!(load_err(v, "order.json").contains("min_ms ≤ median_ms"));
    let mut v = good_json();
    v["results"][0]["size"] = "321x240".into();
    assert!(load_err(v, "size.json").contains("columns x rows"));
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "garbage.json", "{ not json");
    assert!(BenchReport::load(&path)
        .unwrap_err()
        .to_string()
        .contains("garbage.json"));
    let missing = dir.path().join("missing.json");
    assert!(BenchReport::load(&missing)
        .unwrap_err()
        .to_string()
        .contains("missing.json"));
}

#[test]
fn one_clock_cannot_give_alpha_beta() {
    let a = clocked("a.json", report(2600.0, &paper_sizes(), &laws(), |_| 0.0));
    let b = clocked("b.json", report(2600.0, &paper_sizes(), &laws(), |_| 0.1));
    let err = fit_clock(&[a.clone(), b.clone()]).unwrap_err().to_string();
    assert!(err.contains("two or more clock speeds"), "{err}");
    assert!(err.contains("a.json") && err.contains("b.json"), "{err}");
    assert!(err.contains("scaling"), "{err}");
    // The scaling part still works.
    assert!(!fit_all(&[a, b], AlphaBetaMode::Skip, None)
        .unwrap()
        .scaling
        .is_empty());
}

#[test]
fn sizes_that_do_not_match_are_rejected() {
    let a = clocked("a.json", report(700.0, &paper_sizes(), &laws(), |_| 0.0));
    let b = clocked(
        "b.json",
        report(1000.0, &[ImageSize::new(320, 240)], &laws(), |_| 0.0),
    );
    let err = fit_clock(&[a, b]).unwrap_err().to_string();
    assert!(err.starts_with("b.json"), "{err}");
    assert!(err.contains("sizes") && err.contains("a.json"), "{err}");
}

#[test]
fn stages_that_do_not_match_are_rejected() {
    let other = [Law {
        stage: "rectify",
        alpha_ms_per_ns: 1.0,
        beta_ms: 0.1,
        exponent: 1.0,
    }];
    let a = clocked("a.json", report(700.0, &paper_sizes(), &laws(), |_| 0.0));
    let b = clocked("b.json", report(1000.0, &paper_sizes(), &other, |_| 0.0));
    let err = fit_clock(&[a, b]).unwrap_err().to_string();
    assert!(err.contains("b.json") && err.contains("stages"), "{err}");
}

#[test]
fn a_file_without_clock_needs_one() {
    let mut r = report(700.0, &paper_sizes(), &laws(), |_| 0.0);
    r.machine.clock_mhz = None;
    let err = ClockedReport::new("noclock.json".into(), r.clone(), None)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("noclock.json") && err.contains("machine.clock_mhz is missing"),
        "{err}"
    );
    assert!(ClockedReport::new("noclock.json".into(), r.clone(), Some(-5.0)).is_err());
    let ok = ClockedReport::new("noclock.json".into(), r, Some(500.0)).unwrap();
    assert!((ok.clock_period_ns - 2.0).abs() < 1e-12);
}

#[test]
fn a_profile_with_negative_alpha_is_refused() {
    use parallax_bench::ComputeProfile;
    // Time that grows with the clock (as when the clocks of two files are swapped).
    let rising = [Law {
        stage: "disparity",
        alpha_ms_per_ns: -5.0,
        beta_ms: 30.0,
        exponent: 1.0,
    }];
    let slow = clocked("slow.json", report(700.0, &paper_sizes(), &rising, |_| 0.0));
    let fast = clocked(
        "fast.json",
        report(1000.0, &paper_sizes(), &rising, |_| 0.0),
    );
    let fit = fit_all(&[slow, fast], AlphaBetaMode::LeastSquares, None).unwrap();
    let err = ComputeProfile::from_fit(&fit, None, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("negative"), "{err}");
    assert!(
        err.contains("slow.json") && err.contains("fast.json"),
        "{err}"
    );
    // The same data with the clocks the right way round gives a profile.
    let slow = clocked("slow.json", report(700.0, &paper_sizes(), &laws(), |_| 0.0));
    let fast = clocked(
        "fast.json",
        report(1000.0, &paper_sizes(), &laws(), |_| 0.0),
    );
    let fit = fit_all(&[slow, fast], AlphaBetaMode::LeastSquares, None).unwrap();
    let profile = ComputeProfile::from_fit(&fit, None, None).unwrap();
    assert!((profile.alpha_ms_per_ns - 20.0).abs() < 1e-6);
}
