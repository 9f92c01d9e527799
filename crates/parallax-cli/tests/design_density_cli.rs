//! The matcher's density from `parallax bench stereo` through `parallax fit --profile` into
//! `parallax design --profile ... --compare ...`: one profile per matcher, side by side.

use std::path::Path;

mod common;
use common::{assert_fails_mentioning, parallax, read_json, stderr, stdout, Scratch};

/// Bench `algorithm` on the built-in scene at 160x120, fit it, and return the profile path
/// and the bench JSON.
fn profile_of(dir: &Path, algorithm: &str) -> (String, serde_json::Value) {
    let json = dir.join(format!("{algorithm}.json"));
    let json_s = json.display().to_string();
    let o = parallax(&[
        "bench",
        "stereo",
        "--runs",
        "2",
        "--sizes",
        "160x120",
        "--algorithm",
        algorithm,
        "--json",
        &json_s,
    ]);
    assert!(o.status.success(), "bench failed: {}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("density ({algorithm} matcher")),
        "{}",
        stdout(&o)
    );
    let profile = dir.join(format!("{algorithm}.toml"));
    let profile_s = profile.display().to_string();
    let o = parallax(&[
        "fit",
        &json_s,
        "--assume-beta-zero",
        "--profile",
        &profile_s,
    ]);
    assert!(o.status.success(), "fit failed: {}", stderr(&o));
    (profile_s, read_json(&json))
}

#[test]
fn bench_fit_and_design_carry_each_matchers_density_and_compare_them() {
    let dir = Scratch::new("design_density");
    let (bm, bm_bench) = profile_of(dir.path(), "bm");
    let (sgm, sgm_bench) = profile_of(dir.path(), "sgm");
    let measured = |bench: &serde_json::Value, algorithm: &str| {
        assert_eq!(bench["algorithm"], algorithm, "{bench}");
        let d = &bench["density"][0];
        assert_eq!(d["size"], "160x120");
        let p = d["valid_fraction"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0, "{p}");
        p
    };
    let (p_bm, p_sgm) = (measured(&bm_bench, "bm"), measured(&sgm_bench, "sgm"));

    let o = parallax(&["design", "--profile", &bm, "--compare", &sgm, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // the top level is the --profile configuration, as without --compare
    assert!(
        (v["disparity_density"].as_f64().unwrap() - p_bm).abs() < 1e-4,
        "{v}"
    );
    let compare = v["compare"].as_array().unwrap();
    assert_eq!(compare.len(), 2);
    assert_eq!(compare[0]["label"], "bm");
    assert_eq!(compare[1]["label"], "sgm");
    let density = |i: usize| compare[i]["disparity_density"].as_f64().unwrap();
    assert!((density(0) - p_bm).abs() < 1e-4 && (density(1) - p_sgm).abs() < 1e-4);
    // the denser matcher knows the terrain farther (or as far, at equal density)
    let known = |i: usize| compare[i]["known_range_acuity_m"].as_f64().unwrap();
    assert_eq!(known(1) > known(0), density(1) > density(0), "{compare:?}");
    // each one's α: SGM's measured time, not BM's
    assert_ne!(compare[0]["t_stereo_ms"], compare[1]["t_stereo_ms"]);

    let o = parallax(&["design", "--profile", &bm, "--compare", &sgm]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("sgm vs bm: D_response"), "{text}");
    assert!(text.contains("point density rho"), "{text}");

    // without --compare the JSON has no `compare` and keeps its keys
    let plain: serde_json::Value =
        serde_json::from_str(&stdout(&parallax(&["design", "--profile", &bm, "--json"]))).unwrap();
    assert!(plain.get("compare").is_none());
    assert_eq!(
        plain["known_range_acuity_m"],
        compare[0]["known_range_acuity_m"]
    );
}

#[test]
fn a_profile_with_a_bad_density_is_refused_naming_the_key() {
    let dir = Scratch::new("design_bad_density");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[camera]\ndisparity_density = 47.9\n").unwrap();
    let bad_s = bad.display().to_string();
    let err = assert_fails_mentioning(&["design", "--profile", &bad_s], "camera.disparity_density");
    assert!(err.contains("bad.toml"), "{err}");
    assert_fails_mentioning(&["design", "--compare", &bad_s], "camera.disparity_density");
}
