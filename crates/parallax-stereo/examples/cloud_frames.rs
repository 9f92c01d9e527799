//! The point cloud in the camera frame against the ground frame: the same loop
//! (`disparity_to_points_into`), with and without the camera → ground transform, on a
//! synthetic disparity of level ground (Hyperion's rig, the engine's 2 px range limit off),
//! alternating, median of 200 calls each, one thread. Issue #18 asks the ground frame to cost
//! no more than 1.2x the camera frame; `scripts/compare_stages.py` compares the ground frame
//! with `cv2.reprojectImageTo3D`.
//!
//! ```sh
//! taskset -c 1 cargo run --release -p parallax-stereo --example cloud_frames
//! ```

use std::time::Instant;

use parallax_geometry::GroundFromCamera;
use parallax_image::Image;
use parallax_stereo::{disparity_to_points_camera, disparity_to_points_into, RectifiedGeometry};

const CALLS: usize = 200;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ground = GroundFromCamera::from_height_tilt(1.44, 15.0)?;
    println!("size      camera frame  ground frame  ground / camera (median of {CALLS} each)");
    for (w, h) in [(320usize, 240usize), (640, 480), (1241, 376)] {
        let f = w as f64 * 0.82;
        let geometry = RectifiedGeometry {
            width: w,
            height: h,
            f_px: f,
            fy_px: f,
            cx_px: w as f64 / 2.0,
            cy_px: h as f64 / 2.0,
            doffs_px: 0.0,
            baseline_m: 0.2,
        };
        // level ground below the horizon row, none above (as a real frame has)
        let disparity = Image::from_fn(w, h, |_, y| {
            let below = y as f64 - h as f64 / 2.0 + 0.26 * f;
            if below > 0.0 {
                (0.2 * below / 1.44) as f32
            } else {
                f32::INFINITY
            }
        });
        // the buffers, allocated once as the engine keeps them
        let mut out = disparity_to_points_camera(&disparity, &geometry, None)?;
        let mut ray_x = Vec::new();
        let (mut camera_ms, mut ground_ms) = (Vec::new(), Vec::new());
        for _ in 0..CALLS {
            for (frame, times) in [(None, &mut camera_ms), (Some(&ground), &mut ground_ms)] {
                let start = Instant::now();
                disparity_to_points_into(
                    &disparity,
                    &geometry,
                    None,
                    frame,
                    f64::INFINITY,
                    &mut out,
                    &mut ray_x,
                )?;
                times.push(start.elapsed().as_secs_f64() * 1e3);
                std::hint::black_box(&out);
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (c, g) = (median(&mut camera_ms), median(&mut ground_ms));
        println!("{w}x{h:<5} {c:9.3} ms  {g:9.3} ms  {:.2}", g / c);
    }
    Ok(())
}
