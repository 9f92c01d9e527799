//! Prints the corner candidates of one image as JSON (development aid).
fn main() {
    let path = std::env::args().nth(1).unwrap_or_default();
    let Ok(img) = parallax_image::load_gray(&path) else { return };
    let c = parallax_calib::corners::debug_candidates(&img, &parallax_calib::DetectParams::default());
    println!("{}", serde_json::json!(c));
}
