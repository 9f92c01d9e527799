//! `parallax disparity --algorithm sgm` (SGM defaults) against OpenCV StereoSGBM (MODE_SGBM
//! with the peer settings, scripts/sgbm_pair.py), both scored by
//! `shared/tools/eval_disparity.py` exactly as the project is judged: bad-2.0 over all
//! ground-truth pixels and over estimated pixels must each be no worse, on every pair.
//! The four pairs (Middlebury 2003 and 2006, ETH3D, KITTI 2015) are a regression guard: on
//! 3 of the 53 ground-truth pairs StereoSGBM is still better on one figure (docs/sgm.md).
//! Needs python3 with numpy and opencv-python-headless (.ci/run installs them); without
//! them the test skips, except under CI=true.

use std::path::Path;
use std::process::Command;

mod common;
use common::{parallax, python_has_opencv, score, stderr, Scratch};
use parallax_image::testdata::shared_data_or_skip;

#[test]
fn sgm_no_worse_than_stereosgbm() {
    // (name, left, right, gt, gt scale, disparities), paths under shared/data
    let pairs = [
        (
            "mb2003/cones",
            "middlebury2003/cones/im2.png",
            "middlebury2003/cones/im6.png",
            "middlebury2003/cones/disp2.png",
            "4",
            "64",
        ),
        (
            "mb2006t/Baby1",
            "middlebury2006_thirdsize/Baby1/view1.png",
            "middlebury2006_thirdsize/Baby1/view5.png",
            "middlebury2006_thirdsize/Baby1/disp1.png",
            "3",
            "80",
        ),
        (
            "eth3d/terrace_2s",
            "eth3d_two_view_training/two_view_training/terrace_2s/im0.png",
            "eth3d_two_view_training/two_view_training/terrace_2s/im1.png",
            "eth3d_two_view_training/two_view_training_gt/terrace_2s/disp0GT.pfm",
            "1",
            "64",
        ),
        (
            "kitti2015/000045",
            "kitti2015_3frames/leftimage/000045_10.png",
            "kitti2015_3frames/rightimage/000045_10.png",
            "kitti2015_3frames/dispnoc0/000045_10.png",
            "256",
            "96",
        ),
    ];
    if !python_has_opencv() {
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/sgbm_pair.py");
    let s = Scratch::new("sgm-vs-sgbm");
    let mut failures = Vec::new();
    for (name, left, right, gt, scale, ndisp) in pairs {
        let (Some(l), Some(r), Some(g)) = (
            shared_data_or_skip(left),
            shared_data_or_skip(right),
            shared_data_or_skip(gt),
        ) else {
            return;
        };
        let tag = name.replace('/', "_");
        let ours = s.join(&format!("{tag}-parallax-sgm.pfm"));
        let theirs = s.join(&format!("{tag}-stereosgbm.pfm"));
        let o = parallax(&[
            "disparity",
            "--left",
            l.to_str().unwrap(),
            "--right",
            r.to_str().unwrap(),
            "--algorithm",
            "sgm",
            "--num-disparities",
            ndisp,
            "--out",
            ours.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let o = Command::new("python3")
            .arg(&script)
            .args([&l, &r, &theirs])
            .args(["--num-disparities", ndisp, "--mode", "sgbm"])
            .output()
            .expect("run sgbm_pair.py");
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (p, b) = (score(&ours, &g, scale), score(&theirs, &g, scale));
        for key in ["bad2_all", "bad2_est"] {
            let (pv, bv) = (p[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            eprintln!("{name}: {key} Parallax SGM {pv:.2} StereoSGBM {bv:.2}");
            if pv > bv {
                failures.push(format!(
                    "{name}: {key} Parallax SGM {pv:.2} > StereoSGBM {bv:.2}"
                ));
            }
        }
        eprintln!(
            "{name}: density Parallax SGM {:.1} StereoSGBM {:.1}",
            p["density"].as_f64().unwrap(),
            b["density"].as_f64().unwrap()
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
