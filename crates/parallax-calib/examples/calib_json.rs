//! `calib_json CORNERS.json LEFT_PREFIX RIGHT_PREFIX`: calibrates from the `detect`
//! example's corners (development aid).
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let Ok(text) = std::fs::read_to_string(&a[1]) else { return };
    let Ok(v) = serde_json::from_str::<std::collections::BTreeMap<String, Vec<[f64; 2]>>>(&text) else { return };
    let (mut l, mut r) = (Vec::new(), Vec::new());
    for (k, pts) in &v {
        if k.contains(&a[2]) {
            let rk = k.replace(&a[2], &a[3]);
            if let Some(rp) = v.get(&rk) {
                l.push(pts.clone());
                r.push(rp.clone());
            }
        }
    }
    let obj = parallax_calib::object_points(9, 6, 0.025);
    let t = std::time::Instant::now();
    match parallax_calib::calibrate_stereo(&obj, &l, &r, 640, 480, parallax_stereo::DistortionModel::PlumbBob) {
        Ok(s) => println!("{} views rms {:.4} mono {:?} fx {:.3} {:.3} cx {:.2} cy {:.2} d {:?} T {:?} in {:.2}s", l.len(), s.rms_px, s.mono_rms_px, s.left.fx, s.right.fx, s.left.cx, s.left.cy, s.left.distortion.coeffs, s.translation * 1000.0, t.elapsed().as_secs_f64()),
        Err(e) => println!("error {e}"),
    }
}
