//! `parallax demo` end to end: every stage of the story runs and leaves its files.

mod common;
use common::{assert_fails_mentioning, parallax, read_json, stderr, stdout, Scratch};

#[test]
fn demo_runs_the_whole_story_and_writes_its_files() {
    let s = Scratch::new("demo");
    let out = s.join("demo");
    let o = parallax(&["demo", "--out", out.to_str().unwrap(), "--runs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for section in ["== 1.", "== 2.", "== 3.", "== 4.", "== 5.", "== 6."] {
        assert!(text.contains(section), "missing section {section}:\n{text}");
    }
    // The paper's numbers come out of the design report.
    assert!(text.contains("106.2"), "{text}");
    assert!(text.contains("100.5") && text.contains("62.6"), "{text}");
    for file in [
        "scene/im0.png",
        "scene/im1.png",
        "scene/disp0GT.pfm",
        "scene/calib.txt",
        "disparity.pfm",
        "terrain/map.png",
        "terrain/map.json",
    ] {
        assert!(out.join(file).is_file(), "missing {file}");
    }
    // The disparity is scored against the ground truth and is mostly right.
    let line = text
        .lines()
        .find(|l| l.contains("bad-2.0"))
        .expect("a disparity score line");
    let bad2: f64 = line
        .split("bad-2.0 ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .expect("a bad-2.0 percentage");
    assert!(bad2 < 30.0, "{line}");
    // ... and the printed score is the files' own: recount bad-2 over the GT pixels here.
    let estimate = parallax_image::read_pfm(out.join("disparity.pfm")).unwrap();
    let truth = parallax_image::read_pfm(out.join("scene/disp0GT.pfm")).unwrap();
    let (mut gt_pixels, mut good) = (0usize, 0usize);
    for (d, t) in estimate.data().iter().zip(truth.data()) {
        if t.is_finite() {
            gt_pixels += 1;
            good += usize::from(d.is_finite() && (d - t).abs() <= 2.0);
        }
    }
    let recount = 100.0 - 100.0 * good as f64 / gt_pixels as f64;
    assert!(
        (recount - bad2).abs() < 0.051,
        "printed {bad2}, files say {recount:.2}"
    );
    // The terrain line's counts are map.json's.
    let map = read_json(&out.join("terrain/map.json"));
    let safe = map["counts"]["safe"].as_u64().unwrap();
    assert!(
        text.contains(&format!(": {safe} safe,")),
        "{text}\n{}",
        map["counts"]
    );
}

#[test]
fn demo_rejects_bad_options() {
    assert_fails_mentioning(&["demo", "--runs", "0"], "--runs");
    assert_fails_mentioning(&["demo", "--width", "81"], "--width");
}
