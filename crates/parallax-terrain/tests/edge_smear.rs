//! The edge smear (`TerrainParams::edge_smear_px`) on a single stereo frame: a strip of
//! cells holding a rock's surface (half their points 0.5 m up) makes the ground cells in
//! front of it unsafe through their patches' far rows; with the smear's reach the far side
//! of those patches shrinks, so the cells that see the strip only at their far edge are
//! unknown, while the strip itself and the cells right next to it stay unsafe.

mod common;
use common::{level_ground_pixels, stereo_map, stereo_noise};

use parallax_terrain::{CellClass, StereoHeightNoise, TerrainMap, TerrainMapper, TerrainParams};

const F_PX: f64 = 500.0;
/// The strip: y ∈ [4, 4.125) m, |x| < 0.5 m.
const STRIP_Y: (f32, f32) = (4.0, 4.125);

fn noise() -> StereoHeightNoise {
    stereo_noise(F_PX, 0.2, 0.21)
}

/// Level ground ray-cast from a 640x480 camera, every other point of the strip lifted.
fn field() -> Vec<[f32; 3]> {
    level_ground_pixels(F_PX)
        .into_iter()
        .map(|((u, v), mut p)| {
            if (STRIP_Y.0..STRIP_Y.1).contains(&p[1]) && p[0].abs() < 0.5 && (u + v) % 2 == 0 {
                p[2] = 0.5;
            }
            p
        })
        .collect()
}

fn mapped(edge_smear_px: f32) -> TerrainMap {
    let params = TerrainParams {
        edge_smear_px,
        ..TerrainParams::default()
    };
    stereo_map(&field(), params, &noise())
}

/// Classes of the cells with |x| < 0.25 m whose centre lies `rows_in_front` rows in
/// front of the strip (0: the strip itself): (unsafe, unknown, all).
fn row_in_front(map: &TerrainMap, rows_in_front: usize) -> (usize, usize, usize) {
    let g = map.geometry();
    let y = STRIP_Y.0 + 0.5 * g.cell_m - rows_in_front as f32 * g.cell_m;
    let (mut bad, mut unknown, mut all) = (0, 0, 0);
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (cx, cy) = g.cell_centre(col, row);
            if (cy - y).abs() > 0.01 || cx.abs() > 0.25 {
                continue;
            }
            all += 1;
            match map.class(col, row) {
                CellClass::Unsafe => bad += 1,
                CellClass::Unknown => unknown += 1,
                _ => {}
            }
        }
    }
    (bad, unknown, all)
}

#[test]
fn the_far_rows_of_a_patch_lose_a_smeared_surface() {
    let plain = mapped(0.0);
    let smeared = mapped(3.0);
    // Without the smear: the strip and both rows in front of it are unsafe.
    for rows in 0..=2 {
        let (bad, _, all) = row_in_front(&plain, rows);
        assert!(
            all >= 4 && bad == all,
            "row {rows} in front: {bad}/{all} unsafe"
        );
    }
    // With it (3 rows ≈ 0.08 m at 4 m: one cell off the far side): the row two in front,
    // which sees the strip only in its patch's far row, is unknown ...
    let (bad, unknown, all) = row_in_front(&smeared, 2);
    assert_eq!((bad, unknown), (0, all), "two rows in front");
    // ... and the strip and the row next to it stay unsafe.
    for rows in 0..=1 {
        let (bad, _, all) = row_in_front(&smeared, rows);
        assert_eq!(bad, all, "row {rows} in front");
    }
}

#[test]
fn the_smear_is_a_ground_length_of_rows() {
    let n = noise();
    // rows·ρ²/(f·(H − z)) at d 4 m on the ground.
    let expect = 3.0 * (16.0 + 1.44f32 * 1.44) / (500.0 * 1.44);
    assert!((n.ground_length_of_rows_m(3.0, 4.0, 1.44) - expect).abs() < 1e-6);
    assert_eq!(n.ground_length_of_rows_m(3.0, 4.0, 0.0), 0.0);
    assert_eq!(n.ground_length_of_rows_m(0.0, 4.0, 1.44), 0.0);
}

#[test]
fn a_negative_or_nan_smear_is_refused() {
    for bad in [-1.0, f32::NAN, f32::INFINITY] {
        let p = TerrainParams {
            edge_smear_px: bad,
            ..TerrainParams::default()
        };
        assert!(TerrainMapper::new(p).is_err(), "{bad}");
    }
}

/// The strip field (lifted 1 m, every other point) with every point's height perturbed
/// by `times` the stereo model's own σ_h there (uniform, unit variance): a frame `times`
/// noisier than its model, so its measured noise scale is about `times`.
fn noisy_field(times: f32) -> Vec<[f32; 3]> {
    let (n, mut draw) = (noise(), common::uniform(7));
    level_ground_pixels(F_PX)
        .into_iter()
        .map(|((u, v), mut p)| {
            let e = (draw() - 0.5) * 12f32.sqrt() * times * n.height_sigma_m(p);
            if (STRIP_Y.0..STRIP_Y.1).contains(&p[1]) && p[0].abs() < 0.5 && (u + v) % 2 == 0 {
                p[2] = 1.0;
            }
            p[2] += e;
            p
        })
        .collect()
}

#[test]
fn a_noisier_frame_smears_farther() {
    let pts = noisy_field(3.0);
    let map_of = |edge_smear_scaled: bool| {
        let params = TerrainParams {
            edge_smear_px: 1.0,
            edge_smear_scaled,
            // the smear alone: no symmetric position shrink, no sparse cells
            position_sigmas: 0.0,
            min_count_fraction: 0.0,
            cell_scatter: false,
            ..TerrainParams::default()
        };
        let mut mapper = TerrainMapper::new(params).unwrap();
        let map = mapper
            .map_with_variance(&pts, parallax_terrain::HeightVariance::Stereo(&noise()))
            .unwrap()
            .clone();
        (map, mapper.noise_scale())
    };
    let (rows, s) = map_of(false);
    let (scaled, s2) = map_of(true);
    assert!((2.5..3.5).contains(&s) && s == s2, "noise scale {s}");
    // One row is ≈ 0.025 m at 4 m, a fifth of a cell: no shrink, the row two in front of
    // the strip stays unsafe ...
    let (bad, _, all) = row_in_front(&rows, 2);
    assert!(all >= 4 && bad == all, "rows: {bad}/{all} unsafe");
    // ... while s ≈ 3 rows take the far row off its patch: unknown.
    let (bad, unknown, all) = row_in_front(&scaled, 2);
    assert_eq!((bad, unknown), (0, all), "scaled: two rows in front");
    // The strip and the row next to it stay unsafe either way.
    for r in 0..=1 {
        let (bad, _, all) = row_in_front(&scaled, r);
        assert_eq!(bad, all, "scaled: row {r} in front");
    }
}
