//! Fusion over frames: a floor from many poses, a rock from two, and one frame equal to
//! the single-frame map (the gate, the window and the files: `fusion_gate.rs`).

mod common;

use common::{frame_cloud, fused_map, uniform};
use parallax_geometry::{ground_from_ground, GroundFromCamera, RigidTransform, RobotPose};
use parallax_terrain::*;

/// World (= first ground frame) points every 4 cm over the default map, 2.5 mm off every
/// cell edge, with height `h(x, y)`; `None` leaves a hole.
fn world(h: impl Fn(f32, f32) -> Option<f32>) -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for j in 0..250 {
        for i in 0..200 {
            let (x, y) = (-4.0 + 0.0225 + 0.04 * i as f32, 0.0225 + 0.04 * j as f32);
            if let Some(z) = h(x, y) {
                pts.push([x, y, z]);
            }
        }
    }
    pts
}

/// The world points a camera at `map_from_frame` sees (0.8-7.5 m ahead, ±31° across), in
/// its own ground frame, with noise of `sigma_m` (a sum of uniforms, seeded).
fn seen(
    pts: &[[f32; 3]],
    map_from_frame: &RigidTransform,
    sigma_m: f32,
    seed: u64,
) -> Vec<[f32; 3]> {
    let frame_from_map = map_from_frame.inverse();
    let mut rand = uniform(seed);
    let scale = sigma_m * 3f32.sqrt();
    pts.iter()
        .map(|&p| frame_from_map.apply_f32(p))
        .filter(|p| (0.8..7.5).contains(&p[1]) && p[0].abs() <= 0.6 * p[1])
        .map(|[x, y, z]| {
            [
                x,
                y,
                z + scale * (rand() + rand() + rand() + rand() - 2.0) / 2.0,
            ]
        })
        .collect()
}

fn known(map: &TerrainMap) -> usize {
    map.class_counts().known()
}

#[test]
fn a_flat_floor_seen_from_many_poses_stays_flat_and_safe() {
    let floor = world(|_, _| Some(0.0));
    let model = StereoErrorModel {
        focal_px: 526.0,
        baseline_m: 0.2,
        disparity_sigma_px: 0.25,
    };
    let camera = GroundFromCamera::from_height_tilt(1.44, 15.0).unwrap();
    let noise = StereoHeightNoise::new(&model, &camera).unwrap();
    let poses: Vec<RobotPose> = (0..12)
        .map(|k| {
            let k = k as f64;
            RobotPose::planar(k, 0.3 * k, 0.15 * k.sin(), 6.0 * (0.7 * k).sin()).unwrap()
        })
        .collect();
    let mut fused = fused_map(None);
    let mut first_known = 0;
    for (k, pose) in poses.iter().enumerate() {
        let t = ground_from_ground(&poses[0], pose);
        let pts = seen(&floor, &t, 0.01, k as u64 + 1);
        let stats = fused
            .integrate(&pts, HeightVariance::Stereo(&noise), &t)
            .unwrap();
        assert_eq!(
            stats.cells_replaced + stats.cells_rejected,
            0,
            "frame {k}: {stats:?}"
        );
        if k == 0 {
            first_known = known(fused.evaluate());
        }
    }
    let map = fused.evaluate().clone();
    let c = map.class_counts();
    assert_eq!(c.safe, c.known(), "{c:?}");
    assert!(
        c.known() as f64 >= 1.3 * first_known as f64,
        "{c:?} vs {first_known}"
    );
    let geometry = *map.geometry();
    for i in 0..geometry.len() {
        let (col, row) = (i % geometry.cols, i / geometry.cols);
        if map.classes()[i] == CellClass::Unknown {
            continue;
        }
        let z = map.value(Layer::MeanHeight, col, row);
        assert!(z.abs() < 0.01, "cell {col},{row}: {z}");
        assert!(map.value(Layer::Step, col, row) < 0.1);
        assert!(fused.height_variance_m2(col, row) > 0.0);
    }
}

/// Floor with a 0.3 m box over x ∈ [0.5, 0.875], y ∈ [3, 3.375] (cols 36-38, rows 53-55),
/// its faces 1 mm inside so every rock point lies in those nine cells.
fn rock_field() -> Vec<[f32; 3]> {
    let inside = |x: f32, y: f32| (0.5..0.875).contains(&x) && (3.0..3.375).contains(&y);
    let mut pts = world(|x, y| Some(if inside(x, y) { 0.3 } else { 0.0 }));
    for s in 0..=10 {
        for h in 0..=6 {
            let (a, z) = (0.501 + 0.0373 * s as f32, 0.05 * h as f32);
            pts.extend([
                [a, 3.001, z],
                [a, 3.374, z],
                [0.501, a + 2.5, z],
                [0.874, a + 2.5, z],
            ]);
        }
    }
    pts
}

fn high_cells(map: &TerrainMap) -> Vec<(usize, usize)> {
    let g = map.geometry();
    (0..g.len())
        .filter(|&i| map.layer(Layer::MaxHeight)[i] > 0.15)
        .map(|i| (i % g.cols, i / g.cols))
        .collect()
}

#[test]
fn a_rock_seen_from_two_poses_lands_in_the_same_cells() {
    let field = rock_field();
    let a = RobotPose::planar(0.0, 0.0, 0.0, 0.0).unwrap();
    let b = RobotPose::planar(1.0, 1.0, -0.3, -10.0).unwrap();
    let footprint: Vec<(usize, usize)> = (53..=55)
        .flat_map(|r| (36..=38).map(move |c| (c, r)))
        .collect();
    let mut both = fused_map(None);
    for (k, pose) in [a, b].iter().enumerate() {
        let t = ground_from_ground(&a, pose);
        let pts = seen(&field, &t, 0.005, 7 + k as u64);
        let mut alone = fused_map(None);
        alone
            .integrate(&pts, HeightVariance::Constant(1e-4), &t)
            .unwrap();
        assert_eq!(high_cells(alone.evaluate()), footprint, "pose {k} alone");
        both.integrate(&pts, HeightVariance::Constant(1e-4), &t)
            .unwrap();
    }
    let map = both.evaluate();
    assert_eq!(high_cells(map), footprint);
    // The top cell is flat rock: its fused mean is the rock height.
    let top = map.value(Layer::MeanHeight, 37, 54);
    assert!((top - 0.3).abs() < 0.01, "{top}");
    for (c, r) in footprint {
        assert_eq!(map.class(c, r), CellClass::Unsafe, "cell {c},{r}");
    }
}

#[test]
fn one_frame_fused_is_the_single_frame_map() {
    let cloud = frame_cloud(320, 240);
    // The fused cell is the single-frame accumulator: with the uncertainty off, every layer
    // and class agrees.
    let exact = TerrainParams {
        uncertainty_sigmas: 0.0,
        ..TerrainParams::default()
    };
    let mut mapper = TerrainMapper::new(exact.clone()).unwrap();
    let single = mapper.map(&cloud).clone();
    let no_margin = FusionParams {
        uncertainty_sigmas: 0.0,
        ..FusionParams::default()
    };
    let mut fused = FusedTerrainMap::new(exact, no_margin).unwrap();
    let id = RigidTransform::IDENTITY;
    fused
        .integrate(&cloud, HeightVariance::Constant(1e-4), &id)
        .unwrap();
    let map = fused.evaluate();
    assert_eq!(map.classes(), single.classes());
    assert_eq!(map.points_binned(), single.points_binned());
    for layer in Layer::ALL {
        for (a, b) in map.layer(layer).iter().zip(single.layer(layer)) {
            assert!(
                a == b || (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-5 * b.abs().max(1.0),
                "{layer:?}: {a} vs {b}"
            );
        }
    }
    // With it on (the fused map's margin on both), the two σ differ only by the fused
    // variance's spread/n term and the single frame's noise scale: the classes agree on
    // nearly every cell.
    let fusion = FusionParams::default();
    let mut mapper = TerrainMapper::new(TerrainParams {
        uncertainty_sigmas: fusion.uncertainty_sigmas,
        undecided_fraction: fusion.undecided_fraction,
        ..TerrainParams::default()
    })
    .unwrap();
    let single = mapper
        .map_with_variance(&cloud, HeightVariance::Constant(1e-4))
        .unwrap()
        .clone();
    let mut fused = fused_map(None);
    fused
        .integrate(&cloud, HeightVariance::Constant(1e-4), &id)
        .unwrap();
    let map = fused.evaluate();
    let differ = map
        .classes()
        .iter()
        .zip(single.classes())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ * 100 <= map.classes().len(), "{differ} cells differ");
}
