//! The spread cap (`TerrainParams::spread_cap`) on a single stereo frame: the flat top of
//! a wide block 0.4 m high, one row of three of its cells holding 30 % strays from under
//! it (at ground level, as a rock top's pixels given the background's disparity are).
//! Their spread makes the top's patches rough, so the stray cell is unsafe with the
//! cap off; with it the strays' spread is shrunk to what the levels around the cells
//! explain, and the top is not unsafe. Cell means (the step) are the same either way.

mod common;
use common::{level_ground_pixels, stereo_map, stereo_noise};

use parallax_terrain::{CellClass, Layer, TerrainMap, TerrainParams};

const F_PX: f64 = 500.0;
/// The block: y ∈ [NEAR_EDGE_M, 5) m, |x| < 1 m, 0.4 m high; its near edge runs through
/// the middle of the cells of y ∈ [4, 4.125) m, so they mix the top and the ground.
const TOP_M: f32 = 0.4;
const NEAR_EDGE_M: f32 = 4.06;
/// The stray row: y ∈ [4.5, 4.625) m, x ∈ [−0.125, 0.25) m (three cells).
const STRAY_Y: (f32, f32) = (4.5, 4.625);
const STRAY_X: (f32, f32) = (-0.125, 0.25);

fn field() -> Vec<[f32; 3]> {
    level_ground_pixels(F_PX)
        .into_iter()
        .map(|((u, v), mut p)| {
            if (NEAR_EDGE_M..5.0).contains(&p[1]) && p[0].abs() < 1.0 {
                let stray = (STRAY_Y.0..STRAY_Y.1).contains(&p[1])
                    && (STRAY_X.0..STRAY_X.1).contains(&p[0])
                    && (u + 3 * v) % 10 < 3;
                p[2] = if stray { 0.0 } else { TOP_M };
            }
            p
        })
        .collect()
}

fn mapped(spread_cap: f32) -> TerrainMap {
    let params = TerrainParams {
        spread_cap,
        ..TerrainParams::default()
    };
    stereo_map(&field(), params, &stereo_noise(F_PX, 0.2, 0.21))
}

/// The middle stray cell (centre x 0.0625, y 4.5625).
fn stray_cell(map: &TerrainMap) -> (usize, usize) {
    let g = map.geometry();
    (0..g.rows)
        .flat_map(|row| (0..g.cols).map(move |col| (col, row)))
        .find(|&(col, row)| {
            let (x, y) = g.cell_centre(col, row);
            (x - 0.0625).abs() < 0.01 && (y - 4.5625).abs() < 0.01
        })
        .unwrap()
}

#[test]
fn strays_under_a_flat_top_make_it_rough_without_the_cap() {
    let map = mapped(0.0);
    let (col, row) = stray_cell(&map);
    let mean = map.value(Layer::MeanHeight, col, row);
    assert!(
        (0.2..0.35).contains(&mean),
        "the stray cell's mean {mean} holds both levels"
    );
    assert_eq!(
        map.class(col, row),
        CellClass::Unsafe,
        "roughness {} step {}",
        map.value(Layer::Roughness, col, row),
        map.value(Layer::Step, col, row)
    );
}

#[test]
fn the_spread_cap_keeps_the_strays_spread_out_of_the_roughness() {
    let (off, on) = (mapped(0.0), mapped(1.5));
    let (col, row) = stray_cell(&on);
    let (r_off, r_on) = (
        off.value(Layer::Roughness, col, row),
        on.value(Layer::Roughness, col, row),
    );
    assert!(
        r_on < 0.8 * r_off,
        "roughness {r_on} with the cap, {r_off} without"
    );
    assert_ne!(on.class(col, row), CellClass::Unsafe, "roughness {r_on}");
    // the cap touches neither the cell means nor the step
    assert_eq!(
        on.value(Layer::MeanHeight, col, row),
        off.value(Layer::MeanHeight, col, row)
    );
    assert_eq!(
        on.value(Layer::Step, col, row),
        off.value(Layer::Step, col, row)
    );
}

#[test]
fn a_rock_edge_within_the_levels_around_it_is_not_capped() {
    // The block's own near edge: its cells mix the top and the ground in front, which
    // their neighbours show, so the cap leaves them as they are.
    let (off, on) = (mapped(0.0), mapped(1.5));
    let g = on.geometry();
    let mut edge = 0;
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (x, y) = g.cell_centre(col, row);
            if x.abs() < 0.75 && (y - 4.0625).abs() < 0.01 {
                let mean = on.value(Layer::MeanHeight, col, row);
                assert!(
                    (0.05..0.35).contains(&mean),
                    "the edge cell's mean {mean} mixes the top and the ground"
                );
                assert_eq!(
                    on.value(Layer::Roughness, col, row),
                    off.value(Layer::Roughness, col, row)
                );
                edge += usize::from(on.class(col, row) == CellClass::Unsafe);
            }
        }
    }
    assert!(edge > 0, "the block's edge is unsafe");
}

#[test]
fn a_negative_spread_cap_is_rejected() {
    let params = TerrainParams {
        spread_cap: -1.0,
        ..TerrainParams::default()
    };
    assert!(parallax_terrain::TerrainMapper::new(params).is_err());
}
