//! Hostile input through the binary: every case is a clear error (exit code 2, a message
//! that names the flag or file and what was expected), never a panic, a hang, an absurd
//! allocation or silent garbage.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

mod common;
use common::{parallax, stderr, Scratch};

/// Runs `args` and asserts a clean failure whose message contains every needle.
fn assert_fails_with(args: &[&str], needles: &[&str]) {
    let out = parallax(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{err}` does not mention `{n}`");
    }
}

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../parallax-stereo/tests/bad")
        .join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A rectified Middlebury calibration for the corpus' 64x48 image.
fn calib_64x48(dir: &Scratch) -> PathBuf {
    let path = dir.join("calib.txt");
    std::fs::write(
        &path,
        "cam0=[100 0 32; 0 100 24; 0 0 1]\ncam1=[100 0 32; 0 100 24; 0 0 1]\ndoffs=0\nbaseline=100\nwidth=64\nheight=48\nndisp=16\n",
    )
    .expect("write calib");
    path
}

/// A small ground-frame ASCII PLY.
fn ground_cloud(dir: &Scratch) -> PathBuf {
    let path = dir.join("ground.ply");
    let mut text = String::from(
        "ply\nformat ascii 1.0\ncomment frame ground\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
    );
    for (x, y) in [(0.0, 1.0), (0.1, 1.0), (0.0, 1.1), (0.1, 1.1)] {
        text.push_str(&format!("{x} {y} 0\n"));
    }
    std::fs::write(&path, text).expect("write ply");
    path
}

#[test]
fn rectification_alpha_is_checked_even_for_a_rectified_pair() {
    let dir = Scratch::new("bad-alpha");
    let calib = calib_64x48(&dir);
    let img = corpus("left_64x48.png");
    let out = dir.join("d.pfm");
    for alpha in ["5", "NaN"] {
        assert_fails_with(
            &[
                "disparity",
                "--left",
                s(&img),
                "--right",
                s(&img),
                "--calib",
                s(&calib),
                "--num-disparities",
                "16",
                "--alpha",
                alpha,
                "--out",
                s(&out),
            ],
            &["alpha", "[0, 1]"],
        );
    }
    assert!(!out.exists(), "no output may be written on an error");
}

#[test]
fn cloud_ground_pose_must_be_physical() {
    let dir = Scratch::new("bad-pose");
    let calib = calib_64x48(&dir);
    let img = corpus("left_64x48.png");
    let out = dir.join("c.ply");
    for (height, tilt, key) in [
        ("0", "25", "camera_height_m"),
        ("NaN", "25", "camera_height_m"),
        ("1.44", "1000", "tilt_deg"),
        ("1.44", "NaN", "tilt_deg"),
    ] {
        assert_fails_with(
            &[
                "cloud",
                "--left",
                s(&img),
                "--right",
                s(&img),
                "--calib",
                s(&calib),
                "--num-disparities",
                "16",
                "--camera-height-m",
                height,
                "--tilt-deg",
                tilt,
                "--out",
                s(&out),
            ],
            &[key],
        );
    }
}

#[test]
fn calibration_sizes_are_checked_not_cast() {
    assert_fails_with(
        &["calib", "show", s(&corpus("calib_huge_width.txt"))],
        &["calib_huge_width.txt", "width/height", "1..=65536"],
    );
    assert_fails_with(
        &["calib", "show", s(&corpus("opencv_huge_image_size.yml"))],
        &["opencv_huge_image_size.yml", "imageSize"],
    );
    assert_fails_with(
        &["calib", "show", s(&corpus("calib_nan_doffs.txt"))],
        &["calib_nan_doffs.txt", "doffs"],
    );
}

#[test]
fn terrain_grid_and_picture_sizes_are_bounded() {
    let dir = Scratch::new("bad-terrain-size");
    let cloud = ground_cloud(&dir);
    let out = dir.join("map");
    // 20 M cells: refused before any allocation.
    assert_fails_with(
        &[
            "terrain",
            "--cloud",
            s(&cloud),
            "--cell-m",
            "0.002",
            "--out",
            s(&out),
        ],
        &["cells", "exceeds the limit"],
    );
    // 3.2 M cells fit, but map.png at 8 px per cell would be 205 M pixels.
    assert_fails_with(
        &[
            "terrain",
            "--cloud",
            s(&cloud),
            "--cell-m",
            "0.005",
            "--out",
            s(&out),
        ],
        &["--px-per-cell 8", "12800x16000", "at most 4 px per cell"],
    );
    assert_fails_with(
        &[
            "terrain",
            "--cloud",
            s(&cloud),
            "--max-height-m=-1",
            "--out",
            s(&out),
        ],
        &["max_height_m"],
    );
    assert!(!out.exists());
    // The same cloud with sane options maps.
    let ok = parallax(&["terrain", "--cloud", s(&cloud), "--out", s(&out)]);
    assert!(ok.status.success(), "{}", stderr(&ok));
}

#[test]
fn sweep_refuses_an_explosion_of_configurations() {
    let catalog =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../parallax-design/catalog/cpus.toml");
    assert_fails_with(
        &[
            "sweep",
            "--catalog",
            s(&catalog),
            "--max-cpus",
            "1000000000",
        ],
        &["--max-cpus", "1000000000"],
    );
    let widths: Vec<String> = (1..=400).map(|c| c.to_string()).collect();
    assert_fails_with(
        &[
            "sweep",
            "--catalog",
            s(&catalog),
            "--max-cpus",
            "4096",
            "--columns",
            &widths.join(","),
        ],
        &["configurations", "--columns", "--max-cpus"],
    );
}

#[test]
fn bench_net_options_are_checked_before_measuring() {
    let tcp = ["bench", "net", "--transport", "tcp"];
    let case = |extra: &[&str], needle: &str| {
        let args: Vec<&str> = tcp.iter().chain(extra).copied().collect();
        assert_fails_with(&args, &[needle]);
    };
    case(&["--sizes", "0"], "--sizes 0");
    // 100 GB: an error, not an allocation that aborts the process.
    case(&["--sizes", "100000000000"], "--sizes 100000000000");
    case(&["--sizes", "100", "--runs", "0"], "--runs 0");
    case(&["--sizes", "100", "--link-mbit", "0"], "--link-mbit");
    case(
        &["--sizes", "100", "--max-seconds-per-size", "NaN"],
        "--max-seconds-per-size",
    );
}

#[test]
fn distributed_counts_and_durations_are_checked_before_any_session() {
    let base = ["distributed", "--scene", "texture", "--workers", "1"];
    let case = |extra: &[&str], needle: &str| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        assert_fails_with(&args, &[needle]);
    };
    case(&["--frames", "0"], "--frames 0");
    case(&["--baseline-runs", "0"], "--baseline-runs 0");
    case(&["--probe-runs", "0"], "--probe-runs 0");
    // Duration::from_secs_f64 panics on these.
    case(&["--join-timeout-s", "NaN"], "--join-timeout-s");
    case(&["--join-timeout-s", "1e300"], "--join-timeout-s");
    case(&["--cores", "0"], "--cores 0");
    case(
        &["--width", "100000", "--height", "100000"],
        "100000x100000",
    );
    assert_fails_with(
        &["distributed", "--workers", "1000", "--spawn"],
        &["--workers 1000", "1..=64"],
    );
}

#[test]
fn a_cause_is_printed_once() {
    let dir = Scratch::new("bad-chain");
    let missing = dir.join("missing.png");
    let out = parallax(&[
        "disparity",
        "--left",
        s(&missing),
        "--right",
        s(&missing),
        "--out",
        s(&dir.join("d.pfm")),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("missing.png"), "{err}");
    assert_eq!(err.matches("not found").count(), 1, "{err}");
}

/// Runs `args` with standard output closed by the reader before the command writes.
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_parallax"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn parallax");
    drop(child.stdout.take());
    child.wait_with_output().expect("wait for parallax")
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    let dir = Scratch::new("bad-pipe");
    let calib = calib_64x48(&dir);
    for args in [
        vec!["calib", "show", s(&calib)],
        vec!["design"],
        vec!["calib", "show", "--json", s(&calib)],
    ] {
        let out = with_closed_stdout(&args);
        let err = stderr(&out);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.status.success(), "{args:?}: {err}");
    }
}

/// A result file is checked before the work: a folder given as the file is refused at
/// once, and a missing folder is created (nothing is lost after a long run).
#[test]
fn result_files_are_checked_before_the_work() {
    let dir = Scratch::new("outputs");
    assert_fails_with(
        &["bench", "stereo", "--runs", "1", "--json", s(dir.path())],
        &["--json", "is a folder"],
    );
    let nested = dir.join("new/deeper/bench.json");
    let out = parallax(&[
        "bench",
        "stereo",
        "--runs",
        "1",
        "--sizes",
        "80x60",
        "--json",
        s(&nested),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(nested.is_file());
}

/// A robot file without a required key names the key, its range and the file.
#[test]
fn robot_file_missing_a_key_names_the_file() {
    let dir = Scratch::new("robot_missing");
    let robot = dir.join("empty.toml");
    std::fs::write(&robot, "").expect("write robot");
    assert_fails_with(
        &["design", "--robot", s(&robot)],
        &["missing key `robot.velocity_m_s`", "empty.toml"],
    );
}
