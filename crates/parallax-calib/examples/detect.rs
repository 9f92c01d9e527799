//! `cargo run --release -p parallax-calib --example detect -- IMAGE... > corners.json`:
//! detects a 9x6 board in each image and prints the corners as JSON (development aid).
fn main() {
    let mut out = serde_json::Map::new();
    for path in std::env::args().skip(1) {
        let img = match parallax_image::load_gray(&path) {
            Ok(i) => i,
            Err(e) => {
                eprintln!("{path}: {e}");
                continue;
            }
        };
        let t = std::time::Instant::now();
        let r = parallax_calib::find_chessboard(
            &img,
            parallax_calib::BoardSize::Fixed { cols: 9, rows: 6 },
            &parallax_calib::DetectParams::default(),
        );
        eprintln!("{path}: {:?} in {:.1} ms", r.as_ref().map(|c| c.points.len()).map_err(|e| e.to_string()), t.elapsed().as_secs_f64() * 1e3);
        if let Ok(c) = r {
            out.insert(path, serde_json::json!(c.points));
        }
    }
    println!("{}", serde_json::Value::Object(out));
}
