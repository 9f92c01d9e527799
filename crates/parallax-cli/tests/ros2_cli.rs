//! `parallax ros2` against ordinary rclpy nodes (rclpy 9 on rmw_fastrtps_cpp, the PyPI ROS
//! wheels, driven by `scripts/ros2_node_tool.py`), in a network namespace of its own (lo
//! up, multicast on, a 224.0.0.0/4 route on lo: no discovery packet leaves the machine).
//! An rclpy node publishes a rendered drive (images, CameraInfos, odometry) after traffic
//! Parallax must count and survive (an unknown encoding, a CameraInfo for another size, a
//! left image that never pairs); an rclpy subscriber receives every output type, each
//! disparity equal to `parallax disparity` on the same pair; Ctrl-C ends the node cleanly
//! with its --json report.
//!
//! The rclpy side runs on Fast DDS's defaults (no profile XML, the kernel's default
//! 208 KiB UDP receive buffer), as a user's subscriber would: every output message
//! must arrive within [`ARRIVAL_BOUND_MS`] of its left image's publication. A generous
//! bound, not a timing: it catches large samples stuck in slow repair (before the
//! vendored RustDDS patch, a 320x240 PointCloud2 took about 6 s on these defaults).
//!
//! The Python is `PARALLAX_ROS2_PYTHON` (a venv's python with ros-rclpy,
//! ros-rmw-fastrtps-cpp, ros-sensor-msgs, ros-stereo-msgs, ros-nav-msgs and pillow; `.ci/run`
//! makes it), else `.venv/bin/python` at the repository root. Without it, or without
//! `unshare -n` (root), the DDS test prints SKIP and passes, except under CI=true.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{parallax, read_json, read_npy_f32, render_drive_320, stderr, Scratch};

const FRAMES: usize = 3;
const MOUNT: [&str; 4] = ["--camera-height-m", "1.44", "--tilt-deg", "15"];
/// Every output message arrives within this of its left image's publication (one frame
/// at a time, `--wait-each`).
const ARRIVAL_BOUND_MS: f64 = 2000.0;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Skips (SKIP line) or, under CI=true, fails.
fn skip(why: &str) {
    assert!(
        !parallax_image::testdata::under_ci(),
        "CI=true: {why} (the ROS 2 test needs it)"
    );
    parallax_image::testdata::announce_skip(why);
}

/// The venv's python with the ROS 2 wheels, if it imports them.
fn ros_python() -> Option<PathBuf> {
    let python = std::env::var_os("PARALLAX_ROS2_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join(".venv/bin/python"));
    let ok = Command::new(&python)
        .args([
            "-c",
            "import rclpy, sensor_msgs.msg, stereo_msgs.msg, nav_msgs.msg, numpy, PIL",
        ])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        skip(&format!(
            "{} cannot import rclpy, sensor_msgs, stereo_msgs, nav_msgs, numpy and PIL (pip install ros-rclpy ros-rmw-fastrtps-cpp ros-sensor-msgs ros-stereo-msgs ros-nav-msgs pillow into a venv; PARALLAX_ROS2_PYTHON names its python)",
            python.display()
        ));
        return None;
    }
    Some(python)
}

/// Whether this process may make a network namespace (root, `unshare -n`).
fn have_netns() -> bool {
    let ok = Command::new("unshare")
        .args(["-n", "true"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        skip("`unshare -n` is not available (root and util-linux are needed for a network namespace)");
    }
    ok
}

/// Runs `python tool ARGS` inside a fresh network namespace with loopback multicast.
fn in_netns(python: &Path, args: &[&str]) -> std::process::Output {
    let tool = repo().join("scripts/ros2_node_tool.py");
    let quoted: Vec<String> = std::iter::once(s(python))
        .chain(std::iter::once(s(&tool)))
        .chain(args.iter().copied())
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let script = format!(
        "set -e; ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo; \
         unset FASTDDS_DEFAULT_PROFILES_FILE; unset ROS_DOMAIN_ID; exec {}",
        quoted.join(" ")
    );
    Command::new("unshare")
        .args(["-n", "bash", "-c", &script])
        .output()
        .expect("run unshare")
}

fn render_drive(sc: &Scratch) -> PathBuf {
    render_drive_320(&sc.join("drive"), 3)
}

#[test]
fn rclpy_nodes_get_every_output_equal_to_parallax_disparity_and_bad_traffic_is_survived() {
    let Some(python) = ros_python() else {
        return;
    };
    if !have_netns() {
        return;
    }
    let sc = Scratch::new("ros2-node");
    let drive = render_drive(&sc);
    let out = sc.join("out");
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_parallax"));
    let mut args = vec![
        s(&drive),
        s(&out),
        "--parallax",
        s(&bin),
        "--odom",
        "/odom",
        "--wait-each",
        "--period-s",
        "0.1",
        "--bad",
        "encoding",
        "--bad",
        "info-size",
        "--bad",
        "unpaired",
        "--",
    ];
    args.extend_from_slice(&MOUNT);
    let o = in_netns(&python, &args);
    assert!(
        o.status.success(),
        "ros2_node_tool.py: {}\n{}",
        stderr(&o),
        String::from_utf8_lossy(&o.stdout)
    );
    let r = read_json(&out.join("result.json"));
    let node_stderr = r["node_stderr"].as_str().unwrap_or_default().to_string();
    assert_eq!(
        r["node_rc"].as_i64(),
        Some(0),
        "Ctrl-C ends the node cleanly: {node_stderr}"
    );
    // every output type, one per good pair
    for topic in [
        "/stereo/disparity",
        "/stereo/points2",
        "/terrain/grid",
        "/terrain/map",
    ] {
        assert_eq!(
            r["counts"][topic].as_u64(),
            Some(FRAMES as u64),
            "{topic}: {}\nnode: {node_stderr}",
            r["counts"]
        );
    }
    let good: Vec<u64> = r["published_good"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(good.len(), FRAMES);
    // on Fast DDS's defaults, every message arrives promptly (no slow repair)
    for (topic, arrivals) in r["latency_ms"].as_object().unwrap() {
        for a in arrivals.as_array().unwrap() {
            let ms = a[1].as_f64().unwrap();
            assert!(
                ms < ARRIVAL_BOUND_MS,
                "{topic}: a message arrived {ms:.0} ms after its left image (bound {ARRIVAL_BOUND_MS} ms): {}",
                r["latency_ms"]
            );
        }
    }
    let stamps = |topic: &str| -> Vec<u64> {
        r["messages"][topic]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["stamp_ns"].as_u64().unwrap())
            .collect()
    };
    for topic in [
        "/stereo/disparity",
        "/stereo/points2",
        "/terrain/grid",
        "/terrain/map",
    ] {
        assert_eq!(
            stamps(topic),
            good,
            "{topic}: stamped like the input left image"
        );
    }
    for m in r["messages"]["/stereo/points2"].as_array().unwrap() {
        assert_eq!(m["frame_id"], "stereo_left_optical_frame");
        assert_eq!(
            (m["width"].as_u64(), m["height"].as_u64()),
            (Some(320), Some(240))
        );
        assert_eq!(m["fields"], serde_json::json!(["x", "y", "z"]));
        assert!(m["valid"].as_u64().unwrap() > 320 * 240 / 4, "{m}");
    }
    for (topic, frame) in [
        ("/terrain/grid", "parallax_ground"),
        ("/terrain/map", "parallax_map"),
    ] {
        for m in r["messages"][topic].as_array().unwrap() {
            assert_eq!(m["frame_id"], frame, "{topic}");
            assert!(m["known"].as_u64().unwrap() > 0, "{topic}: {m}");
            assert!(m["min"].as_i64().unwrap() >= -1 && m["max"].as_i64().unwrap() <= 100);
        }
    }
    // each disparity equals `parallax disparity` on the same pair, bit for bit
    for (i, m) in r["messages"]["/stereo/disparity"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        assert_eq!(m["frame_id"], "stereo_left_optical_frame");
        assert_eq!(m["encoding"], "32FC1");
        assert!((m["t"].as_f64().unwrap() - 0.2).abs() < 1e-6, "{m}");
        let f = drive.join(format!("frame_{i:03}"));
        let single = sc.join(&format!("single_{i}.pfm"));
        let o = parallax(&[
            "disparity",
            "--left",
            s(&f.join("im0.png")),
            "--right",
            s(&f.join("im1.png")),
            "--calib",
            s(&f.join("calib.txt")),
            "--out",
            s(&single),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let single = parallax_image::read_pfm(&single).unwrap();
        let min = m["min_disparity"].as_f64().unwrap() as f32;
        let (shape, d) = read_npy_f32(&out.join(format!("disparity_{i:03}.npy")));
        assert_eq!(shape, [240, 320]);
        let mut same = 0u64;
        for (k, (&b, &a)) in d.iter().zip(single.data()).enumerate() {
            if a.is_finite() {
                assert!(
                    b >= min && a.to_bits() == b.to_bits(),
                    "frame {i} pixel {k}: ros2 {b}, parallax disparity {a}"
                );
                same += 1;
            } else {
                assert!(b < min, "frame {i} pixel {k}: {b} should be invalid");
            }
        }
        assert_eq!(Some(same), m["valid"].as_u64());
        assert!(same > 320 * 240 / 4, "frame {i}: only {same} valid");
    }
    // the report, written on Ctrl-C: the good frames out, each bad cause counted
    let report = read_json(&out.join("node.json"));
    assert_eq!(
        report["frames_out"].as_u64(),
        Some(FRAMES as u64),
        "{report}"
    );
    assert_eq!(report["realtime"], true);
    let reasons = report["skip_reasons"].as_object().unwrap();
    for cause in ["yuv422", "CameraInfo for 640x480 images", "unpaired image"] {
        assert!(
            reasons.keys().any(|k| k.contains(cause)),
            "{cause} not counted: {report}"
        );
        // warned about once per cause
        let warned = node_stderr
            .lines()
            .filter(|l| l.starts_with("warning:") && l.contains(cause))
            .count();
        assert_eq!(warned, 1, "{cause}: {node_stderr}");
    }
    assert!(report["stages"].as_array().unwrap().len() == 3);
}

#[test]
fn ros2_flags_are_checked_before_joining_the_domain() {
    let o = parallax(&["ros2", "--camera-height-m", "1.44"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--tilt-deg"), "{}", stderr(&o));
    let mut args = vec!["ros2", "--domain-id", "240"];
    args.extend_from_slice(&MOUNT);
    let o = parallax(&args);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("0-232"), "{}", stderr(&o));
    let mut args = vec!["ros2", "--namespace", "stereo"];
    args.extend_from_slice(&MOUNT);
    let o = parallax(&args);
    assert!(
        stderr(&o).contains("--namespace must start with /"),
        "{}",
        stderr(&o)
    );
    let o = Command::new(env!("CARGO_BIN_EXE_parallax"))
        .args(["ros2", "--camera-height-m", "1.44", "--tilt-deg", "15"])
        .env("ROS_DOMAIN_ID", "seven")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("ROS_DOMAIN_ID"), "{}", stderr(&o));
}

#[test]
fn when_the_engine_falls_behind_the_latest_pair_wins_and_drops_are_counted() {
    let Some(python) = ros_python() else {
        return;
    };
    if !have_netns() {
        return;
    }
    let sc = Scratch::new("ros2-behind");
    let drive = render_drive(&sc);
    let out = sc.join("out");
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_parallax"));
    // 4 x 3 pairs back to back, faster than the engine matches them
    let mut args = vec![
        s(&drive),
        s(&out),
        "--parallax",
        s(&bin),
        "--repeat",
        "4",
        "--period-s",
        "0.0",
        "--",
    ];
    args.extend_from_slice(&MOUNT);
    let o = in_netns(&python, &args);
    assert!(o.status.success(), "ros2_node_tool.py: {}", stderr(&o));
    let r = read_json(&out.join("result.json"));
    let node_stderr = r["node_stderr"].as_str().unwrap_or_default().to_string();
    assert_eq!(r["node_rc"].as_i64(), Some(0), "{node_stderr}");
    let good: Vec<u64> = r["published_good"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(good.len(), 4 * FRAMES);
    let report = read_json(&out.join("node.json"));
    let (frames_out, dropped) = (
        report["frames_out"].as_u64().unwrap(),
        report["dropped"].as_u64().unwrap(),
    );
    // each pair is matched or dropped (counted), or lost in the best-effort subscription
    assert!(
        frames_out >= 1 && frames_out + dropped <= good.len() as u64,
        "{report}"
    );
    let disparities: Vec<u64> = r["messages"]["/stereo/disparity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["stamp_ns"].as_u64().unwrap())
        .collect();
    assert_eq!(disparities.len() as u64, frames_out, "{report}");
    // nothing newer supersedes the last pair: it always comes out
    assert_eq!(disparities.last(), good.last(), "{report}");
    assert!(
        disparities.windows(2).all(|w| w[0] < w[1]),
        "in order: {disparities:?}"
    );
}
