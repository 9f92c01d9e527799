//! End-to-end tests of `parallax bench stereo` and `parallax fit`.

use std::path::{Path, PathBuf};

mod common;
use common::{assert_fails_mentioning, parallax, read_json, stderr, stdout, Scratch};

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../parallax-bench/tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

/// A small, quick benchmark into `dir/name`; returns the JSON path.
fn small_bench(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    small_bench_with_table(dir, name, extra).0
}

/// [`small_bench`], also returning the table it prints.
fn small_bench_with_table(dir: &Path, name: &str, extra: &[&str]) -> (PathBuf, String) {
    let out = dir.join(name);
    let out_s = out.display().to_string();
    let mut args = vec![
        "bench",
        "stereo",
        "--runs",
        "3",
        "--sizes",
        "160x120,80x60",
        "--json",
        &out_s,
    ];
    args.extend_from_slice(extra);
    let o = parallax(&args);
    assert!(o.status.success(), "bench failed: {}", stderr(&o));
    (out, stdout(&o))
}

#[test]
fn bench_json_has_the_contract_keys_and_table2_layout() {
    let dir = Scratch::new("json_keys");
    let (out, table) = small_bench_with_table(dir.path(), "bench.json", &[]);
    for head in [
        "preProcessImages",
        "generateDisparity",
        "generatePtCloud",
        "T_stereo",
        "cyc",
        "ms",
    ] {
        assert!(table.contains(head), "table lacks {head:?}:\n{table}");
    }
    let v = read_json(&out);
    let machine = &v["machine"];
    for key in [
        "cpu_model",
        "logical_cores",
        "clock_mhz",
        "os",
        "parallax_version",
        "git_commit",
    ] {
        assert!(machine.get(key).is_some(), "machine lacks {key}: {machine}");
    }
    assert!(machine["logical_cores"].as_u64().unwrap() >= 1);
    assert_eq!(v["runs"].as_u64(), Some(3));
    assert!(v["threads"].as_u64().is_some());
    let results = v["results"].as_array().unwrap();
    let stages = ["rectify", "disparity", "point_cloud", "terrain"];
    assert_eq!(results.len(), 2 * stages.len(), "{results:?}");
    for r in results {
        for key in [
            "size",
            "columns",
            "rows",
            "stage",
            "min_ms",
            "median_ms",
            "max_ms",
            "min_cycles",
        ] {
            assert!(r.get(key).is_some(), "result lacks {key}: {r}");
        }
        let size = format!("{}x{}", r["columns"], r["rows"]);
        assert_eq!(r["size"].as_str(), Some(size.as_str()));
        assert!(stages.contains(&r["stage"].as_str().unwrap()));
        let (min, med, max) = (
            r["min_ms"].as_f64().unwrap(),
            r["median_ms"].as_f64().unwrap(),
            r["max_ms"].as_f64().unwrap(),
        );
        assert!(min > 0.0 && min <= med && med <= max, "{r}");
        if cfg!(target_arch = "x86_64") {
            assert!(r["min_cycles"].as_u64().unwrap() > 0, "{r}");
        }
    }
    // It reads back through the library's validation.
    parallax_bench::BenchReport::load(&out).unwrap();
}

#[test]
fn bench_rejects_bad_options() {
    assert_fails_mentioning(&["bench", "stereo", "--runs", "0"], "--runs");
    assert_fails_mentioning(
        &["bench", "stereo", "--runs", "1", "--sizes", "300x200"],
        "300x200",
    );
    assert_fails_mentioning(
        &[
            "bench",
            "stereo",
            "--left",
            "/nonexistent/l.png",
            "--right",
            "/nonexistent/r.png",
        ],
        "/nonexistent/l.png",
    );
}

#[test]
fn fit_of_the_papers_table2_gives_eq17() {
    let o = parallax(&[
        "fit",
        &fixture("paper_table2_700mhz.json"),
        &fixture("paper_table2_1ghz.json"),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let total = v["fits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["stage"] == "total")
        .unwrap();
    let r2 = |x: f64| (x * 100.0).round() / 100.0;
    assert_eq!(r2(total["alpha_ms_per_ns"].as_f64().unwrap()), 49.53);
    assert_eq!(r2(total["beta_ms"].as_f64().unwrap()), 7.17);
    for f in v["fits"].as_array().unwrap() {
        for key in ["size", "stage", "alpha_ms_per_ns", "beta_ms", "residual_ms"] {
            assert!(f.get(key).is_some(), "fit lacks {key}: {f}");
        }
    }
    assert!(v["scaling"].as_array().unwrap().is_empty());
}

#[test]
fn fit_with_one_clock_errors_but_scaling_only_works() {
    let dir = Scratch::new("one_clock");
    let a = small_bench(dir.path(), "a.json", &[]);
    let a_s = a.display().to_string();
    let o = parallax(&["fit", &a_s, &a_s]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("two or more clock speeds") && err.contains("a.json"),
        "{err}"
    );
    assert!(err.contains("--scaling-only"), "{err}");
    let o = parallax(&["fit", &a_s, "--scaling-only", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let scaling = v["scaling"].as_array().unwrap();
    assert!(!scaling.is_empty());
    for s in scaling {
        assert!(s["exponent"].as_f64().unwrap().is_finite());
        assert!(s["holds_eq8"].is_boolean());
        assert!(s.get("stage").is_some());
    }
    assert!(v["terrain_factor"]["factor"].as_f64().unwrap() >= 1.0);
    // β assumed 0: α = T / T_clk from the one clock.
    let o = parallax(&["fit", &a_s, "--assume-beta-zero", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let report = parallax_bench::BenchReport::load(&a).unwrap();
    let t_clk_ns = report.machine.clock_period_ns().unwrap();
    let fits = v["fits"].as_array().unwrap();
    assert!(!fits.is_empty());
    for f in fits.iter().filter(|f| f["stage"] == "disparity") {
        let size = parallax_bench::ImageSize::parse(f["size"].as_str().unwrap()).unwrap();
        let ms = report.min_ms(size, "disparity").unwrap();
        assert_eq!(f["beta_ms"].as_f64(), Some(0.0));
        assert!((f["alpha_ms_per_ns"].as_f64().unwrap() - ms / t_clk_ns).abs() < 1e-9 * ms);
    }
}

#[test]
fn fit_rejects_bad_files_naming_them() {
    let dir = Scratch::new("bad_files");
    let empty = dir.path().join("noruns.json");
    std::fs::write(
        &empty,
        r#"{"machine":{"clock_mhz":1000},"runs":0,"threads":1,"results":[]}"#,
    )
    .unwrap();
    assert_fails_mentioning(
        &[
            "fit",
            &empty.display().to_string(),
            &fixture("paper_table2_1ghz.json"),
        ],
        "noruns.json",
    );
    // Sizes that differ: the paper's 320x240 against a 160x120/80x60 run.
    let small = small_bench(dir.path(), "small.json", &[]);
    let o = parallax(&[
        "fit",
        &fixture("paper_table2_700mhz.json"),
        &small.display().to_string(),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("small.json") && err.contains("sizes"), "{err}");
    // --clock-mhz must be given per file.
    let o = parallax(&[
        "fit",
        &fixture("paper_table2_700mhz.json"),
        "--clock-mhz",
        "700",
    ]);
    assert!(o.status.success() || stderr(&o).contains("two or more"));
    assert_fails_mentioning(
        &[
            "fit",
            &fixture("paper_table2_700mhz.json"),
            &fixture("paper_table2_1ghz.json"),
            "--clock-mhz",
            "700",
        ],
        "once per file",
    );
}

#[test]
fn clock_override_gives_a_profile_that_design_accepts() {
    let dir = Scratch::new("profile");
    let a = small_bench(dir.path(), "a.json", &[]);
    let a_s = a.display().to_string();
    let profile = dir.path().join("profile.toml");
    let profile_s = profile.display().to_string();
    // The same measurement labelled with two clocks: a degenerate but valid fit input.
    let o = parallax(&[
        "fit",
        &a_s,
        &a_s,
        "--clock-mhz",
        "1000",
        "--clock-mhz",
        "2000",
        "--profile",
        &profile_s,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table: toml::Table = std::fs::read_to_string(&profile).unwrap().parse().unwrap();
    let compute = table["compute"].as_table().unwrap();
    assert!(compute["alpha_ms_per_ns"].as_float().is_some());
    assert!(compute["beta_ms"].as_float().is_some());
    assert_eq!(compute["reference_columns"].as_integer(), Some(160));
    assert!(compute["terrain_factor"].as_float().unwrap() >= 1.0);
    // `parallax design` merges it over the Hyperion preset; at the reference size it must
    // use the measured coefficients as they are (eq. 8 scales by 1).
    let o = parallax(&[
        "design",
        "--preset",
        "hyperion",
        "--profile",
        &profile_s,
        "--set",
        "camera.columns=160",
        "--set",
        "camera.rows=120",
        "--json",
    ]);
    assert!(
        o.status.success(),
        "design rejected the profile: {}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let alpha = compute["alpha_ms_per_ns"].as_float().unwrap();
    let beta = compute["beta_ms"].as_float().unwrap();
    assert!(close(v["alpha_ms_per_ns"].as_f64().unwrap(), alpha), "{v}");
    assert!(close(v["beta_ms"].as_f64().unwrap(), beta), "{v}");
    let terrain_factor = compute["terrain_factor"].as_float().unwrap();
    assert!(
        close(v["terrain_factor"].as_f64().unwrap(), terrain_factor),
        "{v}"
    );
    // Hyperion's 500 MHz: T_stereo = alpha * 2 ns + beta.
    assert!(
        close(v["t_stereo_ms"].as_f64().unwrap(), alpha * 2.0 + beta),
        "{v}"
    );
}
