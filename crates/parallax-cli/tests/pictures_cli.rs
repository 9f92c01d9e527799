//! The pictures people read carry their legend, units and source (#19 item 5):
//! `map.png` has its rings' ranges, the bar's length and a legend strip naming what made
//! it; `overlay.png` a legend strip; the fidelity figures their source and marks.

mod common;

use common::{parallax, render_scene, stderr, Scratch};

fn png_size(path: &std::path::Path) -> (usize, usize) {
    let img = parallax_image::load_rgb(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width, img.height)
}

#[test]
fn map_and_overlay_carry_a_legend_under_the_picture() {
    let dir = Scratch::new("pictures");
    let (l, r, c) = render_scene(&dir.join("scene"), 3, 320, 240);
    let out = dir.join("map");
    let o = parallax(&[
        "terrain",
        "--left",
        l.to_str().unwrap(),
        "--right",
        r.to_str().unwrap(),
        "--calib",
        c.to_str().unwrap(),
        "--camera-height-m",
        "1.44",
        "--tilt-deg",
        "25",
        "--overlay",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
    let (cols, rows) = (
        meta["cols"].as_u64().unwrap(),
        meta["rows"].as_u64().unwrap(),
    );
    // 8 px a cell (the default) for the map, then the legend strip
    let (mw, mh) = png_size(&out.join("map.png"));
    assert_eq!(mw as u64, cols * 8);
    assert!(
        mh as u64 > rows * 8 + 40,
        "map.png {mw}x{mh} has no legend strip"
    );
    let (ow, oh) = png_size(&out.join("overlay.png"));
    assert_eq!(ow, 320);
    assert!(oh > 240 + 30, "overlay.png {ow}x{oh} has no legend strip");
}
