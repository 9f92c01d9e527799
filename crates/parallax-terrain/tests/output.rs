//! Files and drawings: raster orientation of the PFM layers, `map.json` keys, the
//! top-down PNG's marks and the overlay.

use parallax_image::{read_pfm, RgbImage};
use parallax_terrain::{
    map_json, overlay_classes, render_map_picture, render_top_down, with_class_legend,
    write_map_files, CellClass, Layer, RenderOptions, TerrainError, TerrainMapper, TerrainParams,
    SAFE_RGB, SOMEWHAT_SAFE_RGB, UNKNOWN_RGB, UNSAFE_RGB,
};

/// A floor over x ∈ [-1, 1], y ∈ [1, 9] with a 0.5 m wall strip at y ∈ [7, 7.25].
fn scene() -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for j in 0..128 {
        for i in 0..32 {
            let (x, y) = (
                -1.0 + (i as f32 + 0.5) * 0.0625,
                1.0 + (j as f32 + 0.5) * 0.0625,
            );
            pts.push([x, y, if (7.0..7.25).contains(&y) { 0.5 } else { 0.0 }]);
        }
    }
    pts
}

#[test]
fn files_put_forward_at_the_top_and_carry_the_contract_keys() {
    let params = TerrainParams::default();
    let mut mapper = TerrainMapper::new(params.clone()).unwrap();
    let map = mapper.map(&scene()).clone();
    let dir = tempfile::tempdir().unwrap();
    let files = write_map_files(dir.path(), &map, &params, 5, &RenderOptions::default()).unwrap();
    let g = read_pfm(&files.goodness_pfm).unwrap();
    let e = read_pfm(&files.elevation_pfm).unwrap();
    let n = read_pfm(&files.count_pfm).unwrap();
    assert_eq!((g.width(), g.height()), (64, 80));
    // The wall at y = 7.1 m is image row (10 - 7.1) / 0.125 = 23; the floor at y = 2 m is
    // row 64; x = 0.03 m is column 32.
    assert!((e.get(32, 23) - 0.5).abs() < 1e-6);
    assert!(e.get(32, 64).abs() < 1e-6);
    assert!(g.get(32, 23) < 0.2 && g.get(32, 64) > 0.9);
    assert_eq!(n.get(32, 64), 4.0);
    assert_eq!(n.get(0, 64), 0.0);
    assert!(!g.get(0, 64).is_finite() && !e.get(0, 64).is_finite());
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    for key in [
        "cell_m",
        "cols",
        "rows",
        "x_min_m",
        "y_min_m",
        "min_points",
        "safe_above",
        "unsafe_below",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    let c = map.class_counts();
    assert_eq!(j["counts"]["safe"], c.safe);
    assert_eq!(j["counts"]["unsafe"], c.r#unsafe);
    assert_eq!(j["counts"]["somewhat_safe"], c.somewhat_safe);
    assert_eq!(j["counts"]["unknown"], c.unknown);
    assert_eq!(j, map_json(&map, &params, 5));
    assert!(files.png.is_file());
}

#[test]
fn top_down_png_has_class_colours_rings_robot_and_scale_bar() {
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    let map = mapper.map(&scene());
    let k = 8;
    let img = render_top_down(map, &RenderOptions::default());
    assert_eq!((img.width, img.height), (64 * k, 80 * k));
    let g = map.geometry();
    let px = |x: f32, y: f32| {
        let (c, r) = g.cell_of(x, y).unwrap();
        img.get(c * k + k / 2, r * k + k / 2)
    };
    let safe = px(0.3, 3.3);
    let wall = px(0.3, 7.1);
    let unknown = px(-3.0, 5.0);
    assert!(safe[1] > safe[0] && safe[1] > safe[2], "green {safe:?}");
    assert!(wall[0] > wall[1] && wall[0] > wall[2], "red {wall:?}");
    assert_eq!(unknown[0], unknown[1]);
    // A ring 3 m ahead darkens the pixel on it, not the one 4 px before it.
    let row_3m = ((10.0 - 3.0) / 0.125 * k as f32) as usize;
    let on = img.get(32 * k, row_3m);
    let off = img.get(32 * k, row_3m + 4);
    assert!(on[1] < off[1], "ring {on:?} vs {off:?}");
    // The robot marker (white) sits at the bottom centre, on the origin.
    assert_eq!(img.get(32 * k, 80 * k - 4), [255, 255, 255]);
    // The scale bar (white) starts one cell in from the left, near the bottom.
    assert_eq!(img.get(k + 2, 80 * k - 2 * k + 1), [255, 255, 255]);
}

/// Pixels of exactly `rgb` in rows `y0..y1`.
fn count_rgb(img: &RgbImage, y0: usize, y1: usize, rgb: [u8; 3]) -> usize {
    (y0..y1)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) == rgb)
        .count()
}

#[test]
fn map_picture_labels_rings_and_bar_and_carries_a_legend_with_its_source() {
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    let map = mapper.map(&scene());
    let k = 8;
    let options = RenderOptions {
        caption: Some("made by the output test".into()),
        ..RenderOptions::default()
    };
    let body = render_top_down(map, &options);
    let picture = render_map_picture(map, &options, 0.5, 0.2);
    assert_eq!(picture.width, body.width);
    assert!(
        picture.height > body.height + 30,
        "a legend strip under the map"
    );
    // the legend shows every class colour as a swatch
    for rgb in [SAFE_RGB, SOMEWHAT_SAFE_RGB, UNSAFE_RGB, UNKNOWN_RGB] {
        assert!(
            count_rgb(&picture, body.height, picture.height, rgb) > 20,
            "{rgb:?}"
        );
    }
    // ring labels: white label boxes with dark text where the body had none
    let (mut changed, mut dark) = (0, 0);
    for y in 0..body.height {
        for x in 0..body.width {
            let (p, b) = (picture.get(x, y), body.get(x, y));
            if p != b {
                changed += 1;
                if p[0] < 60 && p[1] < 60 && p[2] < 60 {
                    dark += 1;
                }
            }
        }
    }
    assert!(
        changed > 500 && dark > 100,
        "labels: {changed} changed, {dark} dark"
    );
    // the label of the 2 m ring sits on the ring, 25° left of straight ahead
    let g = map.geometry();
    let (x_m, y_m) = (
        -2.0 * 25f32.to_radians().sin(),
        2.0 * 25f32.to_radians().cos(),
    );
    let (c, r) = g.cell_of(x_m, y_m).unwrap();
    let around = (r * k - 6..r * k + 6)
        .flat_map(|y| (c * k - 8..c * k + 8).map(move |x| (x, y)))
        .filter(|&(x, y)| picture.get(x, y) == [255, 255, 255])
        .count();
    assert!(around > 40, "a white label box at the 2 m ring: {around}");
    // without rings or bar, nothing is written over the map body
    let bare = RenderOptions {
        ring_every_m: 0.0,
        scale_bar_m: 0.0,
        ..options.clone()
    };
    let plain = render_map_picture(map, &bare, 0.5, 0.2);
    let body = render_top_down(map, &bare);
    assert!((0..body.height).all(|y| (0..body.width).all(|x| plain.get(x, y) == body.get(x, y))));
}

#[test]
fn overlay_legend_is_stacked_under_the_image() {
    let image = RgbImage::new(320, 100, [90, 90, 90]);
    let out = with_class_legend(&image, "made by a test", 0.5, 0.2);
    assert_eq!(out.width, 320);
    assert!(out.height > 130);
    assert_eq!(out.get(10, 10), [90, 90, 90]);
    assert!(count_rgb(&out, 100, out.height, UNSAFE_RGB) > 20);
}

#[test]
fn overlay_tints_pixels_by_their_cell_and_checks_sizes() {
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    let map = mapper.map(&scene());
    assert_eq!(map.class_at(0.3, 7.1), Some(CellClass::Unsafe));
    let image = RgbImage::new(3, 1, [100, 100, 100]);
    let organised = [[0.3, 7.1, 0.5], [0.3, 3.3, 0.0], [f32::NAN; 3]];
    let out = overlay_classes(&image, &organised, map).unwrap();
    let (red, green, none) = (out.get(0, 0), out.get(1, 0), out.get(2, 0));
    assert!(red[0] > 100 && red[1] < 100, "{red:?}");
    assert!(green[1] > 100 && green[0] < 100, "{green:?}");
    assert_eq!(none, [100, 100, 100]);
    assert!(matches!(
        overlay_classes(&image, &organised[..2], map),
        Err(TerrainError::CloudSize { points: 2, .. })
    ));
    assert!(map.value(Layer::Count, 32, 64) > 0.0);
}
