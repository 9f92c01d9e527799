//! `BagSource` pairs left and right by stamp (exactly, or within the tolerance), waits for
//! CameraInfo that comes after its images, counts what cannot make a frame by reason, and
//! takes rectified topics' P alone with `rectified`.

use std::path::Path;

use parallax_pipeline::{BagSource, BagSourceOptions, BagTopics, FrameSource};
use parallax_ros::bag::BagWriter;
use parallax_ros::msg::{CameraInfo, Header, Image, Time};

const W: u32 = 64;
const H: u32 = 48;

fn header(ns: u64) -> Header {
    Header {
        stamp: Time::from_nanos(ns),
        frame_id: "cam_left_optical".into(),
    }
}

fn image(ns: u64, width: u32, seed: u8) -> Image {
    Image {
        header: header(ns),
        height: H,
        width,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: width,
        data: (0..width * H)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 7) as u8 ^ seed)
            .collect(),
    }
}

fn info(ns: u64, right: bool, d: Vec<f64>) -> CameraInfo {
    let f = 50.0;
    let (cx, cy) = (31.5, 23.5);
    let tx = if right { -f * 0.1 } else { 0.0 };
    CameraInfo {
        header: header(ns),
        height: H,
        width: W,
        distortion_model: "plumb_bob".into(),
        d,
        k: [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [f, 0.0, cx, tx, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

/// Writes `pairs` (left stamp, right stamp, right width) with the CameraInfos after the
/// images of each pair.
fn write_bag(path: &Path, pairs: &[(u64, u64, u32)], d: Vec<f64>) {
    let mut w = BagWriter::create(path).unwrap();
    let t = BagTopics::in_namespace("/stereo");
    let (l, r) = (
        w.add_topic::<Image>(&t.left).unwrap(),
        w.add_topic::<Image>(&t.right).unwrap(),
    );
    let (li, ri) = (
        w.add_topic::<CameraInfo>(&t.left_info).unwrap(),
        w.add_topic::<CameraInfo>(&t.right_info).unwrap(),
    );
    for &(ls, rs, rw) in pairs {
        w.write(l, ls, &image(ls, W, 0)).unwrap();
        w.write(r, rs, &image(rs, rw, 1)).unwrap();
        w.write(li, ls, &info(ls, false, d.clone())).unwrap();
        w.write(ri, rs, &info(rs, true, d.clone())).unwrap();
    }
    w.finish().unwrap();
}

fn read_all(path: &Path, tolerance_ms: f64, rectified: bool) -> (Vec<(u64, bool)>, usize, String) {
    let mut source = BagSource::open(
        path,
        BagSourceOptions {
            topics: BagTopics::in_namespace("/stereo"),
            sync_tolerance_ns: (tolerance_ms * 1e6) as u64,
            rectified,
            odom_topic: None,
        },
    )
    .unwrap();
    let mut frames = Vec::new();
    while let Some(f) = source.next_frame() {
        let f = f.unwrap();
        assert_eq!(f.frame_id, "cam_left_optical");
        let calib = f.pair.calibration.unwrap();
        frames.push((f.stamp_ns, calib.rectified));
    }
    let skipped = source.skipped();
    (frames, skipped.values().sum(), format!("{skipped:?}"))
}

const MS: u64 = 1_000_000;

#[test]
fn pairs_by_stamp_exactly_or_within_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let t0 = 1_700_000_000 * 1_000 * MS;
    // pair 0 exact, pair 1 the right 3 ms late, pair 2 exact
    let pairs = [
        (t0, t0, W),
        (t0 + 100 * MS, t0 + 103 * MS, W),
        (t0 + 200 * MS, t0 + 200 * MS, W),
    ];
    write_bag(&bag, &pairs, vec![0.0; 5]);
    let (frames, skipped, reasons) = read_all(&bag, 0.0, false);
    assert_eq!(
        frames.iter().map(|f| f.0).collect::<Vec<_>>(),
        [t0, t0 + 200 * MS],
        "{reasons}"
    );
    assert_eq!(skipped, 2, "the 3 ms pair's two images: {reasons}");
    assert!(reasons.contains("unpaired"), "{reasons}");
    let (frames, skipped, _) = read_all(&bag, 5.0, false);
    assert_eq!(frames.len(), 3);
    assert_eq!(skipped, 0);
    // zero distortion, identity R, P = K: already rectified
    assert!(frames.iter().all(|f| f.1));
}

#[test]
fn mismatched_sizes_are_counted_and_rectified_uses_p_alone() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let t0 = 1_000 * MS;
    let pairs = [
        (t0, t0, W),
        (t0 + 100 * MS, t0 + 100 * MS, W - 1),
        (t0 + 200 * MS, t0 + 200 * MS, W),
    ];
    write_bag(&bag, &pairs, vec![-0.2, 0.05, 0.0, 0.0, 0.0]);
    let (frames, skipped, reasons) = read_all(&bag, 0.0, false);
    assert_eq!(frames.len(), 2, "{reasons}");
    assert_eq!(skipped, 1);
    assert!(reasons.contains("different sizes"), "{reasons}");
    // distorted: rectified by the calibration; with `rectified`, P alone and no remap
    assert!(frames.iter().all(|f| !f.1));
    let (frames, _, _) = read_all(&bag, 0.0, true);
    assert!(frames.iter().all(|f| f.1));
}

#[test]
fn a_missing_topic_lists_the_bags_topics() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    write_bag(&bag, &[(0, 0, W)], vec![0.0; 5]);
    let mut topics = BagTopics::in_namespace("/stereo");
    topics.right = "/stereo/right/image_rect".into();
    let e = BagSource::open(
        &bag,
        BagSourceOptions {
            topics,
            sync_tolerance_ns: 0,
            rectified: false,
            odom_topic: None,
        },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("no topic /stereo/right/image_rect"), "{e}");
    assert!(
        e.contains("/stereo/right/image_raw (sensor_msgs/msg/Image, 1 messages)"),
        "{e}"
    );
}
