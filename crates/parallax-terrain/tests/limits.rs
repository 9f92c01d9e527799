//! Sizes a user typo can ask for are errors, not allocations of many gigabytes.

use parallax_terrain::{
    GridGeometry, RenderOptions, TerrainError, TerrainMapper, TerrainParams, MAX_CELLS,
    MAX_RENDER_PIXELS,
};

#[test]
fn a_grid_above_the_cell_limit_is_refused() {
    // 8 m x 10 m at 2 mm is 20 M cells.
    let params = TerrainParams {
        cell_m: 0.002,
        ..TerrainParams::default()
    };
    let err = TerrainMapper::new(params).map(|_| ()).unwrap_err();
    assert!(
        matches!(err, TerrainError::GridTooLarge { max, .. } if max == MAX_CELLS),
        "{err}"
    );
    assert!(err.to_string().contains("larger cells"), "{err}");
    // The largest grid allowed is still accepted.
    assert!(GridGeometry::new(0.1, 2048, 2048, 0.0, 0.0).is_ok());
    assert!(GridGeometry::new(0.1, 2048, 2049, 0.0, 0.0).is_err());
}

#[test]
fn a_picture_above_the_pixel_limit_names_the_usable_px_per_cell() {
    // 1600 x 2000 cells (8 m x 10 m at 5 mm) at 8 px per cell is 205 M pixels.
    let g = GridGeometry::from_extent(0.005, 8.0, 10.0).unwrap();
    let options = RenderOptions {
        px_per_cell: 8,
        ..RenderOptions::default()
    };
    let err = options.image_size(&g).unwrap_err();
    match err {
        TerrainError::ImageTooLarge {
            width,
            height,
            max_px_per_cell,
            ..
        } => {
            assert_eq!((width, height), (12_800, 16_000));
            assert_eq!(max_px_per_cell, 4);
            let ok = RenderOptions {
                px_per_cell: max_px_per_cell,
                ..options
            };
            let (w, h) = ok.image_size(&g).unwrap();
            assert!(w * h <= MAX_RENDER_PIXELS);
        }
        other => panic!("unexpected error {other}"),
    }
}

#[test]
fn max_height_must_be_above_the_ground() {
    for bad in [-1.0, 0.0, f32::NAN] {
        let params = TerrainParams {
            max_height_m: bad,
            ..TerrainParams::default()
        };
        let err = params.validate().unwrap_err().to_string();
        assert!(err.contains("max_height_m"), "{err}");
    }
    let keep_all = TerrainParams {
        max_height_m: f32::INFINITY,
        ..TerrainParams::default()
    };
    assert!(keep_all.validate().is_ok());
}

#[test]
fn patch_must_fit_the_map_and_hold_a_cell() {
    let d = TerrainParams::default();
    for bad in [1000.0, d.width_m.min(d.depth_m) * 1.01, d.cell_m * 0.5] {
        let params = TerrainParams {
            patch_m: bad,
            ..TerrainParams::default()
        };
        let err = params.validate().unwrap_err().to_string();
        assert!(err.contains("patch_m"), "{err}");
    }
    assert!(d.validate().is_ok());
}
