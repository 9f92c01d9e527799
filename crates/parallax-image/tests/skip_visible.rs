//! A test that skips for want of data must say so where a plain `cargo test` shows it
//! (libtest captures `eprintln!` of passing tests): this runs its own test binary on a
//! skipping test and reads the binary's stderr.

use std::process::Command;

use parallax_image::testdata::{shared_data_or_skip, skip_line};

/// Skips: the data path does not exist (run only through the test below).
#[test]
#[ignore = "run by skip_is_printed_past_the_capture, with PARALLAX_DATA set to a missing folder"]
fn skipping_probe() {
    assert!(shared_data_or_skip("no_such_set").is_none());
}

#[test]
fn skip_is_printed_past_the_capture() {
    let exe = std::env::current_exe().expect("the test binary's path");
    let missing = std::env::temp_dir().join("parallax-no-such-data-dir");
    let out = Command::new(exe)
        .args([
            "--exact",
            "skipping_probe",
            "--include-ignored",
            "--test-threads",
            "1",
        ])
        .env("PARALLAX_DATA", &missing)
        .env_remove("CI")
        .output()
        .expect("run the test binary");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    // captured output would only show for a failing test: this line is not captured
    assert!(
        stderr.contains("SKIPPED skipping_probe: shared data no_such_set not found"),
        "stderr: {stderr}"
    );
    assert!(stdout.contains("test skipping_probe ... ok"), "{stdout}");
}

#[test]
fn skip_line_names_the_test_and_the_ci_rule() {
    let line = skip_line("my_test", "no python");
    assert!(line.starts_with("SKIPPED my_test: no python"), "{line}");
    assert!(line.contains("CI=true"), "{line}");
}

#[test]
fn ci_turns_the_skip_into_a_failure() {
    let exe = std::env::current_exe().expect("the test binary's path");
    let out = Command::new(exe)
        .args(["--exact", "skipping_probe", "--include-ignored"])
        .env(
            "PARALLAX_DATA",
            std::env::temp_dir().join("parallax-no-such-data-dir"),
        )
        .env("CI", "true")
        .output()
        .expect("run the test binary");
    assert!(
        !out.status.success(),
        "under CI=true a missing data set must fail"
    );
}
