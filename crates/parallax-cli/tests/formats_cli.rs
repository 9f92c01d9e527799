//! Formats people have (#19 item 13): depth images as ROS has them (16UC1 mm, 32FC1 m), a
//! colourised disparity picture, organised clouds, the ground frame in REP-103 axes, and a
//! PLY without a `comment frame` line read with `--cloud-frame`.

mod common;

use std::path::Path;

use common::{assert_fails_mentioning, parallax, read_json, render_scene, stderr, Scratch};
use parallax_image::{load_gray_u16, read_pfm};
use parallax_stereo::{load_calibration, read_ply};

fn run_ok(args: &[&str]) {
    let o = parallax(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn depth_images_follow_ros_conventions_and_the_colour_picture_has_its_bar() {
    let dir = Scratch::new("formats-depth");
    let (l, r, c) = render_scene(&dir.join("scene"), 5, 320, 240);
    let (d, zm, zmm, col) = (
        dir.join("d.pfm"),
        dir.join("z.pfm"),
        dir.join("z.png"),
        dir.join("c.png"),
    );
    run_ok(&[
        "disparity",
        "--left",
        p(&l),
        "--right",
        p(&r),
        "--calib",
        p(&c),
        "--out",
        p(&d),
        "--depth",
        p(&zm),
        "--color",
        p(&col),
    ]);
    run_ok(&[
        "disparity",
        "--left",
        p(&l),
        "--right",
        p(&r),
        "--calib",
        p(&c),
        "--out",
        p(&d),
        "--depth",
        p(&zmm),
    ]);
    let disparity = read_pfm(&d).unwrap();
    let depth_m = read_pfm(&zm).unwrap();
    let depth_mm = load_gray_u16(&zmm).unwrap();
    let g = load_calibration(std::slice::from_ref(&c))
        .unwrap()
        .geometry()
        .unwrap();
    let mut checked = 0;
    for y in (0..240).step_by(7) {
        for x in (0..320).step_by(7) {
            let dv = disparity.get(x, y);
            let (z, mm) = (depth_m.get(x, y), depth_mm.get(x, y));
            if !(dv.is_finite() && f64::from(dv) + g.doffs_px > 0.0) {
                assert!(
                    !z.is_finite() && mm == 0,
                    "no disparity, no depth at {x},{y}"
                );
                continue;
            }
            let want = g.f_px * g.baseline_m / (f64::from(dv) + g.doffs_px);
            assert!((f64::from(z) - want).abs() < 1e-4 * want, "{z} vs {want}");
            let want_mm = (want * 1000.0).round() as u32;
            // 16 bits of millimetres end at 65.535 m: deeper is 0 (none), as ROS has it
            let want_mm = if want_mm > 65535 { 0 } else { want_mm };
            assert_eq!(u32::from(mm), want_mm, "mm at {x},{y}");
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked}");
    let pic = parallax_image::load_rgb(&col).unwrap();
    assert_eq!(pic.width, 320);
    assert!(
        pic.height > 240 + 30,
        "colour bar and caption under the picture"
    );
    // what cannot work is said before any work
    assert_fails_mentioning(
        &[
            "disparity",
            "--left",
            p(&l),
            "--right",
            p(&r),
            "--out",
            p(&d),
            "--depth",
            p(&zm),
        ],
        "--depth needs --calib",
    );
    assert_fails_mentioning(
        &[
            "disparity",
            "--left",
            p(&l),
            "--right",
            p(&r),
            "--calib",
            p(&c),
            "--out",
            p(&d),
            "--depth",
            "z.tif",
        ],
        "16UC1",
    );
    assert_fails_mentioning(
        &[
            "disparity",
            "--left",
            p(&l),
            "--right",
            p(&r),
            "--out",
            p(&d),
            "--color",
            "c.jpg",
        ],
        ".png",
    );
}

#[test]
fn organised_rep103_clouds_and_frameless_ply_files() {
    let dir = Scratch::new("formats-cloud");
    let (l, r, c) = render_scene(&dir.join("scene"), 5, 320, 240);
    let pose = ["--camera-height-m", "1.44", "--tilt-deg", "25"];
    let (ground, rep, org) = (dir.join("g.ply"), dir.join("rep.ply"), dir.join("org.ply"));
    let pair = ["--left", p(&l), "--right", p(&r), "--calib", p(&c)];
    run_ok(&[&["cloud"], &pair[..], &pose[..], &["--out", p(&ground)]].concat());
    run_ok(
        &[
            &["cloud"],
            &pair[..],
            &pose[..],
            &["--rep103", "--out", p(&rep)],
        ]
        .concat(),
    );
    run_ok(&[&["cloud"], &pair[..], &["--organized", "--out", p(&org)]].concat());
    let (g, r103, o) = (
        read_ply(&ground).unwrap(),
        read_ply(&rep).unwrap(),
        read_ply(&org).unwrap(),
    );
    assert_eq!(r103.frame.name(), "ground_rep103");
    assert_eq!(g.points.len(), r103.points.len());
    for (a, b) in g.points.iter().zip(&r103.points) {
        assert_eq!(
            [b[0], b[1], b[2]],
            [a[1], -a[0], a[2]],
            "x forward, y left, z up"
        );
    }
    assert_eq!(
        (o.width, o.height),
        (320, 240),
        "organised: one point per pixel"
    );
    assert_eq!(o.points.len(), 320 * 240);
    assert!(
        o.points.iter().any(|q| q[0].is_nan()),
        "NaN where there is no point"
    );
    assert_fails_mentioning(
        &[&["cloud"], &pair[..], &["--rep103", "--out", p(&rep)]].concat(),
        "--camera-height-m",
    );
    // the same map from the paper's axes and from REP-103's
    let (m1, m2) = (dir.join("m1"), dir.join("m2"));
    run_ok(&["terrain", "--cloud", p(&ground), "--out", p(&m1)]);
    run_ok(&["terrain", "--cloud", p(&rep), "--out", p(&m2)]);
    assert_eq!(
        read_json(&m1.join("map.json"))["counts"],
        read_json(&m2.join("map.json"))["counts"]
    );
    // a PLY without `comment frame`: --cloud-frame says it; a contradiction is an error
    let bare = dir.join("bare.ply");
    let mut bytes = std::fs::read(&ground).unwrap();
    let line = b"comment frame ground\n";
    let at = bytes
        .windows(line.len())
        .position(|w| w == line)
        .expect("the frame line");
    bytes.drain(at..at + line.len());
    std::fs::write(&bare, &bytes).unwrap();
    let m3 = dir.join("m3");
    run_ok(&[
        "terrain",
        "--cloud",
        p(&bare),
        "--cloud-frame",
        "ground",
        "--out",
        p(&m3),
    ]);
    assert_eq!(
        read_json(&m1.join("map.json"))["counts"],
        read_json(&m3.join("map.json"))["counts"]
    );
    assert_fails_mentioning(
        &[
            "terrain",
            "--cloud",
            p(&ground),
            "--cloud-frame",
            "camera-optical",
            "--out",
            p(&m3),
        ],
        "says its frame is `ground`",
    );
}
