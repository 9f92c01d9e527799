//! Locating `../shared/data` for tests and examples.
//!
//! The data lives beside the repository (never inside it). Tests call
//! [`shared_data_or_skip`]: when the data is absent they skip with a message, except
//! under `CI=true`, where absence is a failure.

use std::path::{Path, PathBuf};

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
        if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
            panic!("{msg} (CI=true: real-data tests must not skip)");
        }
        eprintln!("SKIP: {msg}; set PARALLAX_DATA or place shared/data beside the repository");
    }
    found
}
