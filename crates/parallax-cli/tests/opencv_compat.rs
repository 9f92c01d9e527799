//! `parallax disparity` (default settings) against OpenCV StereoBM with the same settings,
//! both scored by `shared/tools/eval_disparity.py` exactly as the project is judged:
//! bad-2.0 over all ground-truth pixels and over estimated pixels must each be no worse.
//! Needs python3 with numpy and opencv-python-headless (.ci/run installs them); without
//! them the test skips, except under CI=true.

use std::path::Path;
use std::process::Command;

mod common;
use common::{parallax, python_has_opencv, score, stderr, Scratch};
use parallax_image::testdata::shared_data_or_skip;

#[test]
fn no_worse_than_stereobm_on_middlebury_pairs() {
    // (dir, left, right, gt, gt scale, disparities)
    let pairs = [
        (
            "middlebury2003/cones",
            "im2.png",
            "im6.png",
            "disp2.png",
            "4",
            "64",
        ),
        (
            "middlebury2003/teddy",
            "im2.png",
            "im6.png",
            "disp2.png",
            "4",
            "64",
        ),
        (
            "middlebury2001/venus",
            "im2.png",
            "im6.png",
            "disp2.pgm",
            "8",
            "32",
        ),
        (
            "middlebury2006_thirdsize/Baby1",
            "view1.png",
            "view5.png",
            "disp1.png",
            "3",
            "80",
        ),
        // the pairs that lost on bad-2 est before the edge refinement
        (
            "middlebury2006_thirdsize/Flowerpots",
            "view1.png",
            "view5.png",
            "disp1.png",
            "3",
            "80",
        ),
        (
            "middlebury2006_thirdsize/Midd2",
            "view1.png",
            "view5.png",
            "disp1.png",
            "3",
            "80",
        ),
        (
            "middlebury2006_thirdsize/Monopoly",
            "view1.png",
            "view5.png",
            "disp1.png",
            "3",
            "80",
        ),
    ];
    if !python_has_opencv() {
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/stereobm_pair.py");
    let s = Scratch::new("opencv-compat");
    for (dir, left, right, gt, scale, ndisp) in pairs {
        let Some(dir_path) = shared_data_or_skip(dir) else {
            return;
        };
        let (l, r, g) = (dir_path.join(left), dir_path.join(right), dir_path.join(gt));
        let ours = s.join(&format!("{}-parallax.pfm", dir.replace('/', "_")));
        let theirs = s.join(&format!("{}-stereobm.pfm", dir.replace('/', "_")));
        let o = parallax(&[
            "disparity",
            "--algorithm",
            "bm",
            "--left",
            l.to_str().unwrap(),
            "--right",
            r.to_str().unwrap(),
            "--num-disparities",
            ndisp,
            "--out",
            ours.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{dir}: {}", stderr(&o));
        let o = Command::new("python3")
            .arg(&script)
            .args([&l, &r, &theirs])
            .args(["--num-disparities", ndisp])
            .output()
            .expect("run stereobm_pair.py");
        assert!(
            o.status.success(),
            "{dir}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (p, b) = (score(&ours, &g, scale), score(&theirs, &g, scale));
        for key in ["bad2_all", "bad2_est"] {
            let (pv, bv) = (p[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            eprintln!("{dir}: {key} Parallax {pv:.2} StereoBM {bv:.2}");
            assert!(pv <= bv, "{dir}: {key} Parallax {pv:.2} > StereoBM {bv:.2}");
        }
    }
}
