//! Locating `../shared/data` for tests and examples.
//!
//! The data lives beside the repository (never inside it). Tests call
//! [`shared_data_or_skip`]: when the data is absent they skip with a message, except
//! under `CI=true`, where absence is a failure. A skipped test still shows as `ok` in
//! `cargo test`, so [`announce_skip`] writes its line past the test harness's output
//! capture: the user sees `SKIPPED <test>: <reason>` beside the test's `ok`.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Whether this run is CI (`CI=true`), where a test must fail rather than skip.
pub fn under_ci() -> bool {
    std::env::var("CI").map(|v| v == "true").unwrap_or(false)
}

/// The line [`announce_skip`] prints for the test named `test`.
pub fn skip_line(test: &str, reason: &str) -> String {
    format!("SKIPPED {test}: {reason} (it reports ok; under CI=true it fails instead)")
}

/// Tells the user that the running test skipped, and why. libtest captures only the
/// `print!` family, so the line goes straight to the process's stderr and shows in a
/// plain `cargo test` run, next to the test's `ok`. The test's name is its thread's.
pub fn announce_skip(reason: &str) {
    let thread = std::thread::current();
    let line = skip_line(thread.name().unwrap_or("a test"), reason);
    // Nothing sensible to do if stderr is gone.
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// The shared data directory: `$PARALLAX_DATA`, else the first `shared/data` found
/// beside an ancestor of the current crate (or working) directory.
pub fn shared_data_dir() -> Option<PathBuf> {
    if let Ok(dir) = std::env::var("PARALLAX_DATA") {
        let p = PathBuf::from(dir);
        return p.is_dir().then_some(p);
    }
    let start = std::env::var("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .or_else(|_| std::env::current_dir())
        .ok()?;
    start
        .ancestors()
        .map(|a| a.join("shared").join("data"))
        .find(|p| p.is_dir())
}

/// `shared/data/<relative>` if it exists. When it does not: `None` with a skip
/// message, or a panic under `CI=true` (so CI cannot silently skip real-data tests).
pub fn shared_data_or_skip(relative: impl AsRef<Path>) -> Option<PathBuf> {
    let relative = relative.as_ref();
    let found = shared_data_dir()
        .map(|d| d.join(relative))
        .filter(|p| p.exists());
    if found.is_none() {
        let msg = format!("shared data {} not found", relative.display());
        if under_ci() {
            panic!("{msg} (CI=true: real-data tests must not skip)");
        }
        announce_skip(&format!(
            "{msg}; set PARALLAX_DATA or place shared/data beside the repository"
        ));
    }
    found
}
