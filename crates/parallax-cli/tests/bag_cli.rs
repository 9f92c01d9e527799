//! `parallax run --bag … --out-bag …` against an independent writer and reader (the
//! `rosbags` Python library, `scripts/ros_bag_tool.py`): bags of a rendered drive in mono8,
//! bgr8 and CompressedImage png come out as one DisparityImage, PointCloud2 and
//! OccupancyGrid per pair, each disparity equal to `parallax disparity` on the same pair;
//! bad input (a truncated bag, a missing topic, an encoding it cannot decode, sizes that do
//! not fit) is a clear error or a counted skip, and the frames before it are kept.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{
    parallax, python_has, read_json, read_npy_f32, render_drive_320, stderr, stdout, Scratch,
};

const FRAMES: usize = 3;
const MOUNT: [&str; 4] = ["--camera-height-m", "1.44", "--tilt-deg", "15"];

fn tool() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/ros_bag_tool.py")
}

fn have_rosbags() -> bool {
    python_has(&["rosbags", "numpy", "PIL"], "rosbags, numpy and pillow")
}

#[track_caller]
fn python(args: &[&str]) {
    let o = Command::new("python3")
        .arg(tool())
        .args(args)
        .output()
        .expect("run python3");
    assert!(
        o.status.success(),
        "ros_bag_tool.py {args:?}: {}",
        stderr(&o)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn render_drive(s_: &Scratch) -> PathBuf {
    render_drive_320(&s_.join("drive"), FRAMES)
}

/// Runs `parallax run --bag bag --out-bag out --json json` with `extra` flags.
fn run_bag(bag: &Path, out: &Path, json: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        "--bag",
        s(bag),
        "--out-bag",
        s(out),
        "--json",
        s(json),
    ];
    args.extend_from_slice(&MOUNT);
    args.extend_from_slice(extra);
    parallax(&args)
}

#[test]
fn each_variant_gives_one_message_of_each_per_pair_equal_to_parallax_disparity() {
    if !have_rosbags() {
        return;
    }
    let sc = Scratch::new("bag-variants");
    let drive = render_drive(&sc);
    // `parallax disparity` on each pair, with the same (default) matcher flags
    let singles: Vec<_> = (0..FRAMES)
        .map(|i| {
            let f = drive.join(format!("frame_{i:03}"));
            let out = sc.join(&format!("single_{i}.pfm"));
            let o = parallax(&[
                "disparity",
                "--left",
                s(&f.join("im0.png")),
                "--right",
                s(&f.join("im1.png")),
                "--calib",
                s(&f.join("calib.txt")),
                "--out",
                s(&out),
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            parallax_image::read_pfm(&out).unwrap()
        })
        .collect();
    for encoding in ["mono8", "bgr8", "png"] {
        let bag = sc.join(&format!("in_{encoding}"));
        python(&["write", s(&drive), s(&bag), "--encoding", encoding]);
        let (out, json) = (
            sc.join(&format!("out_{encoding}")),
            sc.join(&format!("{encoding}.json")),
        );
        let o = run_bag(&bag, &out, &json, &[]);
        assert!(o.status.success(), "{encoding}: {}", stderr(&o));
        let r = read_json(&json);
        assert_eq!(r["frames_out"].as_u64(), Some(FRAMES as u64), "{encoding}");
        assert_eq!(r["skipped"].as_u64(), Some(0), "{encoding}: {r}");
        let dump = sc.join(&format!("dump_{encoding}"));
        python(&["read", s(&out), s(&dump)]);
        let counts = read_json(&dump.join("counts.json"));
        for topic in ["/stereo/disparity", "/stereo/points2", "/terrain/grid"] {
            assert_eq!(
                counts["topics"][topic].as_u64(),
                Some(FRAMES as u64),
                "{encoding}: {topic} in {counts}"
            );
        }
        let frames = counts["frames"].as_array().unwrap();
        assert_eq!(frames.len(), FRAMES, "{encoding}: one stamp per pair");
        for (i, f) in frames.iter().enumerate() {
            // stamped like the input left image (the writer's 10 frames a second)
            let stamp = (1_700_000_000u64 * 10 + i as u64) * 100_000_000;
            assert_eq!(f["stamp_ns"].as_u64(), Some(stamp), "{encoding} {i}");
            assert_eq!(f["log_time_ns"].as_u64(), Some(stamp));
            assert_eq!(f["frame_id"], "stereo_left_optical_frame");
            assert_eq!(f["cloud_frame_id"], "stereo_left_optical_frame");
            assert_eq!(f["encoding"], "32FC1");
            assert_eq!(f["delta_d"].as_f64(), Some(0.125));
            assert!((f["t"].as_f64().unwrap() - 0.2).abs() < 1e-6, "{f}");
            assert!((f["f"].as_f64().unwrap() - 263.15377).abs() < 1e-3, "{f}");
            assert_eq!(f["cloud_fields"], serde_json::json!(["x", "y", "z"]));
            assert_eq!(
                (f["cloud_width"].as_u64(), f["cloud_height"].as_u64()),
                (Some(320), Some(240))
            );
            let valid = f["valid"].as_u64().unwrap();
            let cloud_valid = f["cloud_valid"].as_u64().unwrap();
            assert!(cloud_valid > 0 && cloud_valid <= valid, "{f}");
            assert!(f["grid_known"].as_u64().unwrap() > 0, "{f}");
            assert!(
                f["grid_min"].as_i64().unwrap() >= -1 && f["grid_max"].as_i64().unwrap() <= 100
            );
            // the disparity: the same valid pixels (below min_disparity = invalid, the
            // message's rule) and the same values, bit for bit
            let min = f["min_disparity"].as_f64().unwrap() as f32;
            let (shape, d) = read_npy_f32(&dump.join(format!("disparity_{i:03}.npy")));
            assert_eq!(shape, [240, 320]);
            let single = &singles[i];
            let mut same = 0;
            for (k, (&b, &a)) in d.iter().zip(single.data()).enumerate() {
                if a.is_finite() {
                    assert!(
                        b >= min && a.to_bits() == b.to_bits(),
                        "{encoding} frame {i} pixel {k}: bag {b}, parallax disparity {a}"
                    );
                    same += 1;
                } else {
                    assert!(
                        b < min,
                        "{encoding} frame {i} pixel {k}: {b} should be invalid"
                    );
                }
            }
            assert_eq!(same as u64, valid);
            assert!(
                same > 320 * 240 / 4,
                "{encoding} frame {i}: only {same} valid"
            );
        }
    }
}

#[test]
fn bad_input_is_a_clear_error_or_a_counted_skip_and_earlier_frames_are_kept() {
    if !have_rosbags() {
        return;
    }
    let sc = Scratch::new("bag-bad");
    let drive = render_drive(&sc);
    let bag = sc.join("good");
    python(&["write", s(&drive), s(&bag), "--encoding", "mono8"]);

    // a missing topic: the error names it and lists the bag's topics
    let o = run_bag(
        &bag,
        &sc.join("o1"),
        &sc.join("o1.json"),
        &["--left-topic", "/cam/nope"],
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("/cam/nope")
            && e.contains("/stereo/left/image_raw (sensor_msgs/msg/Image, 3 messages)"),
        "{e}"
    );
    assert!(
        !sc.join("o1").exists(),
        "no output bag for a run that never started"
    );

    // truncated: a copy of the bag cut after its first pair (folder and lone .mcap); the
    // error names the file, the frames before the cut come out in a complete bag
    let mcap = bag.join("good.mcap");
    let bytes = std::fs::read(&mcap).unwrap();
    let cut_dir = sc.join("cut");
    std::fs::create_dir(&cut_dir).unwrap();
    std::fs::copy(bag.join("metadata.yaml"), cut_dir.join("metadata.yaml")).unwrap();
    let cut_at = bytes.len() * 3 / 5;
    std::fs::write(cut_dir.join("good.mcap"), &bytes[..cut_at]).unwrap();
    let lone = sc.join("cut.mcap");
    std::fs::write(&lone, &bytes[..cut_at]).unwrap();
    for (input, name) in [(&cut_dir, "cut-folder"), (&lone, "cut-lone")] {
        let (out, json) = (sc.join(name), sc.join(&format!("{name}.json")));
        let o = run_bag(input, &out, &json, &[]);
        let e = stderr(&o);
        assert!(!o.status.success(), "{name}: a truncated bag must fail");
        assert!(
            e.contains("truncated") && e.contains(".mcap"),
            "{name}: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
        let r = read_json(&json);
        let kept = r["frames_out"].as_u64().unwrap();
        assert!((1..FRAMES as u64).contains(&kept), "{name}: {r}");
        assert!(r["source_error"].as_str().unwrap().contains("truncated"));
        let dump = sc.join(&format!("{name}-dump"));
        python(&["read", s(&out), s(&dump)]);
        let counts = read_json(&dump.join("counts.json"));
        assert_eq!(counts["topics"]["/stereo/disparity"].as_u64(), Some(kept));
    }

    // an encoding it cannot decode, left and right of different sizes, CameraInfo for
    // another size: every pair skipped and counted by reason, no panic
    for (flags, reason) in [
        (vec!["--encoding", "yuv422"], "yuv422"),
        (vec!["--bad", "sizes"], "different sizes"),
        (vec!["--bad", "info-size"], "CameraInfo for 640x480 images"),
    ] {
        let b = sc.join(&format!("bad-{}", flags[1]));
        let mut args = vec!["write", s(&drive), s(&b)];
        args.extend_from_slice(&flags);
        python(&args);
        let (out, json) = (sc.join(&format!("out-{}", flags[1])), sc.join("bad.json"));
        let o = run_bag(&b, &out, &json, &[]);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let r = read_json(&json);
        assert_eq!(r["frames_out"].as_u64(), Some(0), "{flags:?}: {r}");
        assert_eq!(r["skipped"].as_u64(), Some(FRAMES as u64), "{flags:?}: {r}");
        let reasons = r["skip_reasons"].to_string();
        assert!(reasons.contains(reason), "{flags:?}: {reasons}");
        assert!(stdout(&o).contains(reason), "{}", stdout(&o));
    }
}

#[test]
fn with_odometry_the_fused_map_comes_out_as_parallax_terrain_sequence_makes_it() {
    if !have_rosbags() {
        return;
    }
    let sc = Scratch::new("bag-odom");
    let drive = render_drive(&sc);
    let bag = sc.join("odom");
    python(&["write", s(&drive), s(&bag), "--odom", "/odom"]);
    // the render's own mount (its calib.txt: 1.44 m, 25 degrees)
    let mount = ["--camera-height-m", "1.44", "--tilt-deg", "25"];
    let (out, json) = (sc.join("out"), sc.join("odom.json"));
    let mut args = vec![
        "run",
        "--bag",
        s(&bag),
        "--odom-topic",
        "/odom",
        "--out-bag",
        s(&out),
        "--json",
        s(&json),
    ];
    args.extend_from_slice(&mount);
    let o = parallax(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let dump = sc.join("dump");
    python(&["read", s(&out), s(&dump)]);
    let counts = read_json(&dump.join("counts.json"));
    assert_eq!(
        counts["topics"]["/terrain/map"].as_u64(),
        Some(FRAMES as u64)
    );
    let frames = counts["frames"].as_array().unwrap();
    let known: Vec<u64> = frames
        .iter()
        .map(|f| f["map_known"].as_u64().unwrap())
        .collect();
    assert_eq!(frames[0]["map_frame_id"], "parallax_map");
    assert!(
        known.windows(2).all(|w| w[1] > w[0]),
        "the map grows: {known:?}"
    );
    // the same drive fused by `parallax terrain --sequence` (the poses.txt the odometry came
    // from): the same known cells
    let fused = sc.join("fused");
    let mut args = vec!["terrain", "--sequence", s(&drive), "--out", s(&fused)];
    args.extend_from_slice(&mount);
    let o = parallax(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = read_json(&fused.join("map.json"));
    let c = &m["counts"];
    let reference = ["safe", "somewhat_safe", "unsafe"]
        .iter()
        .map(|k| c[k].as_u64().unwrap())
        .sum::<u64>();
    assert_eq!(known[FRAMES - 1], reference, "{c}");
    let last = &frames[FRAMES - 1];
    assert_eq!(
        (last["map_width"].as_u64(), last["map_height"].as_u64()),
        (m["rows"].as_u64(), m["cols"].as_u64()),
        "forward cells are the grid's x"
    );
}
