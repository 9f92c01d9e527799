//! The position margin (`TerrainParams::position_sigmas`) on a single stereo frame: a
//! rock whose surface the sensor also saw in the ground cell in front of it (a point's
//! range error moves it along its ray) does not make the ground one patch further in
//! front unsafe, while the rock itself stays an obstacle and flat ground stays clear.

mod common;
use common::{classes_in, stereo_map, stereo_noise};

use parallax_terrain::{
    CellClass, HeightVariance, StereoHeightNoise, TerrainMap, TerrainMapper, TerrainParams,
};

fn noise() -> StereoHeightNoise {
    stereo_noise(500.0, 0.3, 0.5)
}

/// Points every 3 cm over x ∈ [−2, 2], y ∈ [2, 6] on the surface `h` (no noise: the
/// test is about where the points are, not their scatter).
fn cloud(h: impl Fn(f32, f32) -> f32) -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for i in 0..134 {
        for j in 0..134 {
            let (x, y) = (-2.0 + i as f32 * 0.03, 2.0 + j as f32 * 0.03);
            pts.push([x, y, h(x, y)]);
        }
    }
    pts
}

fn mapped(pts: &[[f32; 3]], position_sigmas: f32) -> TerrainMap {
    let params = TerrainParams {
        position_sigmas,
        // this option alone: the round-7 defaults' other single-frame options off
        cell_scatter: false,
        min_count_fraction: 0.0,
        edge_smear_px: 0.0,
        ..TerrainParams::default()
    };
    stereo_map(pts, params, &noise())
}

/// A 0.3 m block over x ∈ [−0.2, 0.2], y ∈ [4.5, 4.75]; with `leak`, its surface also
/// shows in the 0.125 m of ground in front of it (y ∈ [4.375, 4.5]).
fn block(leak: bool) -> impl Fn(f32, f32) -> f32 {
    move |x: f32, y: f32| {
        let front = if leak { 4.375 } else { 4.5 };
        if x.abs() <= 0.2 && (front..4.75).contains(&y) {
            0.3
        } else {
            0.0
        }
    }
}

#[test]
fn a_rock_seen_a_cell_nearer_does_not_make_the_ground_further_in_front_unsafe() {
    // σ_pos at 4.2 m: σ_h = Z·H·σ_d/(f·b) ≈ 0.02 m, times d/H ≈ 2.9: ≈ 0.058 m; k_pos 2
    // shrinks the 5-cell patch by one row on each side.
    let pts = cloud(block(true));
    let (plain, margin) = (mapped(&pts, 0.0), mapped(&pts, 2.0));
    // The true hazard reaches two cells (the patch radius) in front of the block, down
    // to y = 4.25; the leak moves it one cell nearer, to the row centred at 4.1875.
    let front = ((-0.3, 0.3), (4.13, 4.24));
    let (without, _) = classes_in(&plain, front.0, front.1);
    let (with, unknown) = classes_in(&margin, front.0, front.1);
    assert!(
        without > 0,
        "the leak makes that row unsafe without the margin"
    );
    assert_eq!(with, 0, "with the margin: {with} unsafe");
    // ... and it is unknown there, not safe: the step is within the position error.
    assert_eq!(unknown, without);
    // The block itself, and the ground the truth puts in its patch, stay unsafe.
    assert_eq!(margin.class_at(0.0, 4.625), Some(CellClass::Unsafe));
    assert_eq!(margin.class_at(0.0, 4.3125), Some(CellClass::Unsafe));
    // The margin only ever turns unsafe cells unknown (here also the true hazard's
    // edge two rows in front of a clean block, which it cannot tell from a leak).
    let clean = cloud(block(false));
    let (a, b) = (mapped(&clean, 0.0), mapped(&clean, 2.0));
    let g = *a.geometry();
    let mut changed = 0;
    for (i, (x, y)) in a.classes().iter().zip(b.classes()).enumerate() {
        if x == y {
            continue;
        }
        changed += 1;
        assert!(*x == CellClass::Unsafe && *y == CellClass::Unknown);
        // ... and only at the patch's reach along the ray: two rows in front of or behind it.
        let (_, cy) = g.cell_centre(i % g.cols, i / g.cols);
        assert!(
            (4.25..4.375).contains(&cy) || (4.875..5.0).contains(&cy),
            "{cy}"
        );
    }
    assert!(changed > 0);
    assert_eq!(b.class_at(0.0, 4.625), Some(CellClass::Unsafe));
}

#[test]
fn flat_ground_is_unchanged_and_maps_without_the_stereo_model_ignore_the_margin() {
    let flat = cloud(|x, y| 0.02 * (3.0 * x).sin() + 0.01 * (2.0 * y).cos());
    let map = mapped(&flat, 2.0);
    let (bad, _) = classes_in(&map, (-1.7, 1.7), (2.3, 5.7));
    assert_eq!(bad, 0);
    // A constant variance has no ray: the position margin does not apply.
    let pts = cloud(block(true));
    let params = TerrainParams {
        position_sigmas: 2.0,
        ..TerrainParams::default()
    };
    let with = TerrainMapper::new(params)
        .unwrap()
        .map_with_variance(&pts, HeightVariance::Constant(4e-4))
        .unwrap()
        .clone();
    let without = TerrainMapper::new(TerrainParams::default())
        .unwrap()
        .map_with_variance(&pts, HeightVariance::Constant(4e-4))
        .unwrap()
        .clone();
    assert!(with.classes() == without.classes());
    assert!(TerrainMapper::new(TerrainParams {
        position_sigmas: -1.0,
        ..TerrainParams::default()
    })
    .is_err());
}
