//! Helpers shared by the CLI's end-to-end tests: a scratch directory and running the binary.
#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch directory under the system temp dir, unique per process and test,
/// removed on drop.
pub struct Scratch(PathBuf);

impl Scratch {
    pub fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("parallax-cli-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create scratch directory");
        Self(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the `parallax` binary built for these tests.
pub fn parallax(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_parallax"))
        .args(args)
        .output()
        .expect("run parallax")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `parallax args`, which must fail with a message containing `needle`; returns the
/// message.
#[track_caller]
pub fn assert_fails_mentioning(args: &[&str], needle: &str) -> String {
    let o = parallax(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    assert!(err.contains(needle), "{err}");
    err
}

/// Renders a rock field of `width x height` into `dir` (`parallax render --seed SEED`);
/// returns its left image, right image and calibration.
pub fn render_scene(dir: &Path, seed: u32, width: u32, height: u32) -> (PathBuf, PathBuf, PathBuf) {
    let o = parallax(&[
        "render",
        "--seed",
        &seed.to_string(),
        "--width",
        &width.to_string(),
        "--height",
        &height.to_string(),
        "--out",
        dir.to_str().expect("a UTF-8 scratch path"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (
        dir.join("im0.png"),
        dir.join("im1.png"),
        dir.join("calib.txt"),
    )
}

/// Renders a drive of `frames` 320x240 frames 0.5 m apart into `dir` (`parallax render
/// --frames`); returns `dir`.
pub fn render_drive_320(dir: &Path, frames: usize) -> PathBuf {
    let o = parallax(&[
        "render",
        "--frames",
        &frames.to_string(),
        "--step-m",
        "0.5",
        "--width",
        "320",
        "--height",
        "240",
        "--out",
        dir.to_str().expect("a UTF-8 scratch path"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    dir.to_path_buf()
}

/// A float32 `.npy` (version 1, C order), as Python's tools write them: shape and values.
pub fn read_npy_f32(path: &Path) -> (Vec<usize>, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{}", path.display());
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(header.contains("'<f4'") && header.contains("'fortran_order': False"));
    let shape_text = header.split("'shape': (").nth(1).unwrap();
    let shape: Vec<usize> = shape_text[..shape_text.find(')').unwrap()]
        .split(',')
        .filter(|v| !v.trim().is_empty())
        .map(|v| v.trim().parse().unwrap())
        .collect();
    let data = bytes[10 + len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    (shape, data)
}

/// The JSON document in the file at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Whether python3 has numpy and cv2; skips (prints SKIP) without them, fails under CI=true.
pub fn python_has_opencv() -> bool {
    python_has(&["cv2", "numpy"], "numpy and opencv-python-headless")
}

/// Whether python3 imports every one of `modules`; without them a test prints SKIP naming
/// `packages` (what to pip install) and passes, except under CI=true, where it fails.
pub fn python_has(modules: &[&str], packages: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {}", modules.join(", "))])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            !parallax_image::testdata::under_ci(),
            "CI=true: python3 with {packages} is required"
        );
        parallax_image::testdata::announce_skip(&format!(
            "python3 with {packages} not available (pip install them)"
        ));
    }
    ok
}

/// `shared/tools/eval_disparity.py EST GT --gt-scale S`, its JSON line.
pub fn score(est: &Path, gt: &Path, gt_scale: &str) -> serde_json::Value {
    let tools = parallax_image::testdata::shared_data_dir()
        .and_then(|d| d.parent().map(|p| p.join("tools/eval_disparity.py")))
        .expect("shared/tools beside shared/data");
    let o = Command::new("python3")
        .arg(tools)
        .arg(est)
        .arg(gt)
        .args(["--gt-scale", gt_scale])
        .output()
        .expect("run eval_disparity.py");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("eval_disparity.py prints JSON")
}
