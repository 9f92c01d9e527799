//! Renders one scene: `cargo run --release -p parallax-scene --example render_scene -- SEED OUT_DIR [WIDTH HEIGHT SUPERSAMPLE ROCKS]`
//! (the same as `parallax render`, without the CLI).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let out = args.get(2).cloned().unwrap_or_else(|| "scene".to_string());
    let width: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(640);
    let height: usize = args.get(4).map(|s| s.parse()).transpose()?.unwrap_or(480);
    let supersample: usize = args.get(5).map(|s| s.parse()).transpose()?.unwrap_or(3);
    let rocks: usize = args
        .get(6)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(parallax_scene::DEFAULT_ROCKS);
    let p = parallax_scene::SceneParams {
        seed,
        width,
        height,
        supersample,
        rocks,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let scene = parallax_scene::render_scene(&p)?;
    println!("render {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    parallax_scene::write_scene(&scene, &out)?;
    let t = std::time::Instant::now();
    let _ = parallax_scene::builtin_scene(320, 240)?;
    println!("builtin 320x240 {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    Ok(())
}
