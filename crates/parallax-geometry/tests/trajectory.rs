//! TUM pose files and the frames of a drive: good files, every bad line named, the
//! ground ← ground transform of straight and turning drives.

use parallax_geometry::*;

const GOOD: &str = "# t x y z qx qy qz qw\n\
\n\
0.0 0 0 0 0 0 0 1\n\
  # indented comment\n\
0.1\t0.5 0 0 0 0 0 1\n\
0.2 1.0 0.1 0.0 0 0 0.0995 0.9955\n";

fn line_error(text: &str) -> (usize, PoseLineProblem, String) {
    match parse_tum_poses(text, "poses.txt") {
        Err(e @ GeometryError::PoseLine { .. }) => {
            let msg = e.to_string();
            let GeometryError::PoseLine { line, problem, .. } = e else {
                unreachable!()
            };
            (line, problem, msg)
        }
        other => panic!("expected a line error, got {other:?}"),
    }
}

#[test]
fn a_good_file_skips_comments_and_blanks_and_normalises_quaternions() {
    let poses = parse_tum_poses(GOOD, "poses.txt").unwrap();
    assert_eq!(poses.len(), 3);
    assert_eq!(poses[1].time_s(), 0.1);
    assert_eq!(poses[1].translation_m(), [0.5, 0.0, 0.0]);
    let q = poses[2].quaternion_xyzw();
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12, "{q:?}");
}

#[test]
fn each_bad_line_is_named_with_what_was_expected() {
    let head = "# header\n0 0 0 0 0 0 0 1\n";
    let cases: [(&str, usize, &str); 7] = [
        ("1 0 0 0 0 0 1\n", 3, "7 fields: expected 8"),
        ("1 0 0 0 0 0 0 1 9\n", 3, "9 fields"),
        (
            "1 0 zero 0 0 0 0 1\n",
            3,
            "field `y` = `zero`: expected a number",
        ),
        (
            "1 0 0 NaN 0 0 0 1\n",
            3,
            "field `z` = `NaN`: expected a finite number",
        ),
        (
            "1 inf 0 0 0 0 0 1\n",
            3,
            "field `x` = `inf`: expected a finite number",
        ),
        ("1 0 0 0 0 0 0 1.1\n", 3, "norm 1.1"),
        ("\n0 0 0 0 0 0 0 1\n", 4, "not after 0 s on line 2"),
    ];
    for (tail, want_line, want_text) in cases {
        let (line, _, msg) = line_error(&format!("{head}{tail}"));
        assert_eq!(line, want_line, "{tail:?}: {msg}");
        assert!(
            msg.starts_with(&format!("poses.txt, line {want_line}: ")),
            "{msg}"
        );
        assert!(msg.contains(want_text), "{tail:?}: {msg}");
    }
    let (_, problem, _) = line_error("0 0 0 0 0 0 0 0.5\n");
    assert_eq!(
        problem,
        PoseLineProblem::NonUnitQuaternion {
            norm: 0.5,
            tolerance: QUATERNION_NORM_TOLERANCE
        }
    );
    let (line, problem, _) = line_error("0 0 0 0 0 0 0 1\n-1 0 0 0 0 0 0 1\n");
    assert_eq!(line, 2);
    assert!(matches!(
        problem,
        PoseLineProblem::TimeNotIncreasing {
            previous_line: 1,
            ..
        }
    ));
}

#[test]
fn a_pose_count_other_than_one_per_frame_names_the_line() {
    assert_eq!(
        parse_tum_poses_for_frames(GOOD, "p.txt", 3).unwrap().len(),
        3
    );
    let fewer = parse_tum_poses_for_frames(GOOD, "p.txt", 4)
        .unwrap_err()
        .to_string();
    assert!(
        fewer.contains("3 poses for 4 frames") && fewer.contains("ends at line 6"),
        "{fewer}"
    );
    let more = parse_tum_poses_for_frames(GOOD, "p.txt", 2)
        .unwrap_err()
        .to_string();
    assert!(more.contains("line 6 holds pose 3"), "{more}");
}

#[test]
fn files_round_trip_and_a_missing_file_names_its_path() {
    let poses: Vec<RobotPose> = (0..4)
        .map(|k| RobotPose::planar(0.1 * k as f64, 0.5 * k as f64, 0.01, 3.0 * k as f64).unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("poses.txt");
    std::fs::write(&path, format_tum_poses(&poses)).unwrap();
    assert_eq!(read_tum_poses(&path).unwrap(), poses);
    assert_eq!(read_tum_poses_for_frames(&path, 4).unwrap(), poses);
    let missing = dir.path().join("nope.txt");
    let e = read_tum_poses(&missing).unwrap_err();
    assert!(
        matches!(&e, GeometryError::Io { path, .. } if path == &missing),
        "{e}"
    );
}

fn close(a: [f64; 3], b: [f64; 3]) {
    assert!(
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9),
        "{a:?} vs {b:?}"
    );
}

#[test]
fn ground_right_is_odom_minus_y_at_the_identity_pose() {
    let pose = RobotPose::planar(0.0, 0.0, 0.0, 0.0).unwrap();
    close(
        odom_from_ground(&pose).apply([1.0, 0.0, 0.0]),
        [0.0, -1.0, 0.0],
    );
    close(
        odom_from_ground(&pose).apply([0.0, 2.0, 0.5]),
        [2.0, 0.0, 0.5],
    );
}

#[test]
fn a_straight_drive_moves_the_ground_frame_forward() {
    // base along odometry x, 0.5 m a frame: frame k's ground origin is (0, 0.5 k) in frame 0's.
    let first = RobotPose::planar(0.0, 10.0, -3.0, 0.0).unwrap();
    let third = RobotPose::planar(0.2, 11.0, -3.0, 0.0).unwrap();
    let t = ground_from_ground(&first, &third);
    close(t.translation_m(), [0.0, 1.0, 0.0]);
    close(t.apply([0.4, 2.0, 0.3]), [0.4, 3.0, 0.3]);
}

#[test]
fn a_turned_robot_sees_its_forward_as_the_first_frames_left() {
    // Second pose 1 m ahead, turned 90° left: 1 m ahead of it is odom (1, 1), which is
    // 1 m left (x = −1) and 1 m forward in the first ground frame.
    let first = RobotPose::planar(0.0, 0.0, 0.0, 0.0).unwrap();
    let second = RobotPose::planar(1.0, 1.0, 0.0, 90.0).unwrap();
    let t = ground_from_ground(&first, &second);
    close(t.apply([0.0, 1.0, 0.0]), [-1.0, 1.0, 0.0]);
    close(t.apply([1.0, 0.0, 0.2]), [0.0, 2.0, 0.2]);
    // A far odometry origin changes nothing (composed in f64).
    let far = |p: &RobotPose| {
        let o = p.translation_m();
        RobotPose::new(
            p.time_s(),
            [o[0] + 1e6, o[1] - 2e6, o[2]],
            p.quaternion_xyzw(),
        )
        .unwrap()
    };
    let t_far = ground_from_ground(&far(&first), &far(&second));
    close(t_far.apply([1.0, 0.0, 0.2]), [0.0, 2.0, 0.2]);
    assert_eq!(
        t_far.apply_f32([1.0, 0.0, 0.2]).map(|v| (v * 1e4).round()),
        [0.0, 2e4, 2e3]
    );
}
