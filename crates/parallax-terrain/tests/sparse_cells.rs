//! Sparse cells (`TerrainParams::min_count_fraction`) on a single stereo frame: the
//! camera's pixel density on level ground is f²·(H − z)/Z³ per m², and a cell holding far
//! fewer points than that (mostly in a rock's occlusion shadow, its few points strays of
//! the depth edge) is unknown instead of making its neighbours unsafe, while a rock seen
//! densely stays an obstacle.

mod common;
use common::{classes_in, level_ground_pixels, stereo_map, stereo_noise};

use parallax_terrain::{
    HeightVariance, StereoHeightNoise, TerrainMap, TerrainMapper, TerrainParams,
};

const F_PX: f64 = 500.0;

fn noise() -> StereoHeightNoise {
    stereo_noise(F_PX, 0.2, 0.21)
}

/// One ground point per pixel of a 640x480 camera (principal point at the centre) over
/// level ground, ray-cast exactly (camera frame: x right, y down, z forward).
fn floor_pixels() -> Vec<[f32; 3]> {
    level_ground_pixels(F_PX)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

fn mapped(pts: &[[f32; 3]], min_count_fraction: f32) -> TerrainMap {
    let params = TerrainParams {
        min_count_fraction,
        ..TerrainParams::default()
    };
    stereo_map(pts, params, &noise())
}

fn in_box(p: &[f32; 3], x: (f32, f32), y: (f32, f32)) -> bool {
    (x.0..x.1).contains(&p[0]) && (y.0..y.1).contains(&p[1])
}

#[test]
fn the_ground_pixel_density_counts_the_pixels_of_level_ground() {
    let (pts, n) = (floor_pixels(), noise());
    // Boxes of 0.5 m across by 1 m along (a cell would count whole pixel rows: 2 or 3
    // at 6 m), the density integrated over 20 x 20 samples of the box.
    let (w, d) = (0.5f32, 1.0f32);
    for &(x, y) in &[
        (0.0f32, 3.0f32),
        (0.5, 4.0),
        (-1.0, 5.0),
        (0.0, 6.0),
        (1.0, 7.5),
    ] {
        let (x0, y0) = (x - w / 2.0, y - d / 2.0);
        let count = pts
            .iter()
            .filter(|p| in_box(p, (x0, x0 + w), (y0, y0 + d)))
            .count() as f32;
        let mut expect = 0.0;
        for i in 0..20 {
            for j in 0..20 {
                let (sx, sy) = (
                    x0 + (i as f32 + 0.5) * w / 20.0,
                    y0 + (j as f32 + 0.5) * d / 20.0,
                );
                expect += n.ground_pixels_per_m2([sx, sy, 0.0]) * w * d / 400.0;
            }
        }
        assert!(
            (count - expect).abs() <= 0.06 * expect,
            "({x}, {y}): {count} pixels, density says {expect}"
        );
    }
    // Nothing at or above the camera, nothing behind it.
    assert_eq!(n.ground_pixels_per_m2([0.0, 3.0, 1.44]), 0.0);
    assert_eq!(n.ground_pixels_per_m2([0.0, -30.0, 0.0]), 0.0);
}

/// The floor with the cell x ∈ [0, 0.125), y ∈ [5, 5.125) hidden (its floor pixels gone)
/// and holding 4 stray points at 0.3 m, where level ground there shows ≈ 40 pixels; and
/// that cell's box.
#[allow(clippy::type_complexity)]
fn stray_scene() -> (Vec<[f32; 3]>, ((f32, f32), (f32, f32))) {
    let stray = ((0.0f32, 0.125f32), (5.0f32, 5.125f32));
    let mut pts: Vec<[f32; 3]> = floor_pixels()
        .into_iter()
        .filter(|p| !in_box(p, stray.0, stray.1))
        .collect();
    pts.extend((0..4).map(|i| [0.03 + 0.02 * i as f32, 5.06, 0.3]));
    (pts, stray)
}

#[test]
fn a_sparse_cell_of_strays_is_unknown_and_a_dense_rock_stays_unsafe() {
    let (pts, stray) = stray_scene();
    let around = ((-0.5, 0.6), (4.5, 5.6));
    let (bad_off, _) = classes_in(&mapped(&pts, 0.0), around.0, around.1);
    assert!(
        bad_off >= 9,
        "without the fraction the strays make {bad_off} unsafe cells"
    );
    let with = mapped(&pts, 0.25);
    assert_eq!(classes_in(&with, around.0, around.1).0, 0);
    assert_eq!(classes_in(&with, stray.0, stray.1), (0, 1));
    // A 0.3 m block seen with its full pixel count (every floor pixel over it raised)
    // stays an obstacle with the fraction on, and the flat floor elsewhere stays clear.
    let rock = ((-1.25, -0.75), (3.5, 4.0));
    let raised: Vec<[f32; 3]> = floor_pixels()
        .into_iter()
        .map(|p| {
            if in_box(&p, rock.0, rock.1) {
                [p[0], p[1], 0.3]
            } else {
                p
            }
        })
        .collect();
    let map = mapped(&raised, 0.25);
    assert!(classes_in(&map, rock.0, rock.1).0 >= 9);
    assert_eq!(classes_in(&map, (1.0, 3.0), (2.0, 7.0)).0, 0);
}

#[test]
fn a_fraction_outside_zero_to_one_is_refused() {
    for bad in [-0.1, 1.5, f32::NAN] {
        assert!(TerrainMapper::new(TerrainParams {
            min_count_fraction: bad,
            ..TerrainParams::default()
        })
        .is_err());
    }
}

#[test]
fn points_binned_after_a_stereo_map_drop_its_sparse_cells() {
    // with the fraction the strays' cell is unknown, without the stereo model (a plain
    // `map`) its neighbours are unsafe
    let (pts, _) = stray_scene();
    let params = TerrainParams {
        min_count_fraction: 0.25,
        ..TerrainParams::default()
    };
    let plain = TerrainMapper::new(params.clone())
        .unwrap()
        .map(&pts)
        .clone();
    let mut mapper = TerrainMapper::new(params).unwrap();
    let stereo = mapper
        .map_with_variance(&pts, HeightVariance::Stereo(&noise()))
        .unwrap()
        .clone();
    let around = ((-0.5, 0.6), (4.5, 5.6));
    assert_ne!(
        classes_in(&stereo, around.0, around.1),
        classes_in(&plain, around.0, around.1)
    );
    // more points (none here) binned on top: the cells are no longer the ones the stereo
    // model described, so the next evaluation is the plain one
    mapper.bin_more(&[]);
    let again = mapper.evaluate().clone();
    let g = plain.geometry();
    for row in 0..g.rows {
        for col in 0..g.cols {
            assert_eq!(
                again.class(col, row),
                plain.class(col, row),
                "cell ({col}, {row})"
            );
        }
    }
}
