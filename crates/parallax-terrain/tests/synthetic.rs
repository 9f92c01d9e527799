//! Synthetic clouds with known answers: flat, step, ramp, sparse, tilted camera.

use parallax_geometry::GroundFromCamera;
use parallax_terrain::{CellClass, Layer, TerrainMap, TerrainMapper, TerrainParams};

/// Points every `spacing_m` over the default 8 m × 10 m extent (slightly jittered so no
/// point sits on a cell edge), height from `height(x, y)`.
fn grid_points(spacing_m: f32, height: impl Fn(f32, f32) -> f32) -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    let n_x = (8.0 / spacing_m) as usize;
    let n_y = (10.0 / spacing_m) as usize;
    for j in 0..n_y {
        for i in 0..n_x {
            let jitter = 0.2 * spacing_m * (((i * 7 + j * 13) % 5) as f32 / 5.0 - 0.4);
            let x = -4.0 + (i as f32 + 0.5) * spacing_m + jitter;
            let y = (j as f32 + 0.5) * spacing_m - jitter;
            pts.push([x, y, height(x, y)]);
        }
    }
    pts
}

fn map_of(params: TerrainParams, pts: &[[f32; 3]]) -> TerrainMap {
    let mut mapper = TerrainMapper::new(params).unwrap();
    mapper.map(pts).clone()
}

#[test]
fn flat_plane_is_all_safe_and_flat() {
    // 4 points per 12.5 cm cell, at ground level and on a plateau 25 m up (cancellation).
    for z0 in [0.0f32, 25.0] {
        let map = map_of(TerrainParams::default(), &grid_points(0.0625, |_, _| z0));
        let c = map.class_counts();
        assert_eq!(c.safe, map.geometry().len(), "z0={z0}: {c:?}");
        for l in [Layer::Slope, Layer::Roughness, Layer::Step] {
            let worst = map.layer(l).iter().fold(0f32, |a, &b| a.max(b));
            assert!(worst < 1e-3, "z0={z0} {l:?} worst {worst}");
        }
        assert!(map.layer(Layer::Goodness).iter().all(|&g| g > 0.999));
        assert!(map
            .layer(Layer::MeanHeight)
            .iter()
            .all(|&z| (z - z0).abs() < 1e-4));
    }
}

#[test]
fn step_of_h_obs_is_unsafe_along_its_edge_only() {
    let params = TerrainParams::default();
    let edge_y = 5.0;
    let r = params.patch_radius_cells() as f32;
    for (h, edge_unsafe) in [
        (params.max_step_m, true),
        (1.5 * params.max_step_m, true),
        (0.3 * params.max_step_m, false),
    ] {
        let map = map_of(
            params.clone(),
            &grid_points(0.0625, |_, y| if y >= edge_y { h } else { 0.0 }),
        );
        let g = *map.geometry();
        for row in 0..g.rows {
            let (_, y) = g.cell_centre(0, row);
            let cells_from_edge = ((y - edge_y).abs() / g.cell_m - 0.5).round();
            for col in 0..g.cols {
                let class = map.class(col, row);
                if cells_from_edge <= r - 1.0 && edge_unsafe {
                    assert_eq!(class, CellClass::Unsafe, "h={h} y={y} col={col}");
                } else if cells_from_edge > r {
                    assert_eq!(class, CellClass::Safe, "h={h} y={y} col={col}");
                }
            }
        }
        if !edge_unsafe {
            assert_eq!(map.class_counts().r#unsafe, 0, "h={h}");
        }
    }
}

#[test]
fn ramp_of_30_deg_is_unsafe_at_20_deg_limit_and_gentle_ramp_is_safe() {
    // A large step limit isolates the slope hazard.
    let params = TerrainParams {
        max_slope_deg: 20.0,
        max_step_m: 10.0,
        ..TerrainParams::default()
    };
    for (angle_deg, along_x) in [(30.0f32, false), (30.0, true), (8.0, false)] {
        let t = angle_deg.to_radians().tan();
        let map = map_of(
            params.clone(),
            &grid_points(0.0625, |x, y| if along_x { x * t } else { y * t }),
        );
        let slopes = map.layer(Layer::Slope);
        assert!(
            slopes.iter().all(|s| (s - angle_deg).abs() < 0.05),
            "{angle_deg}: {:?}",
            &slopes[..4]
        );
        let c = map.class_counts();
        if angle_deg > params.max_slope_deg {
            assert_eq!(c.r#unsafe, map.geometry().len(), "{angle_deg}: {c:?}");
        } else {
            assert_eq!(c.safe, map.geometry().len(), "{angle_deg}: {c:?}");
        }
    }
    // With the default step limit the 30° ramp is unsafe too (its patch rises > h_obs).
    let t = 30f32.to_radians().tan();
    let map = map_of(TerrainParams::default(), &grid_points(0.0625, |_, y| y * t));
    assert_eq!(map.class_counts().r#unsafe, map.geometry().len());
}

#[test]
fn sparse_points_give_unknown() {
    let params = TerrainParams::default();
    // One point per cell (< min_points = 3): all unknown, yet counted and with elevation.
    let map = map_of(params.clone(), &grid_points(0.125, |_, _| 0.0));
    assert_eq!(map.class_counts().unknown, map.geometry().len());
    assert!(map.layer(Layer::Count).iter().all(|&n| n == 1.0));
    assert!(map.layer(Layer::Goodness).iter().all(|g| g.is_nan()));
    assert!(map.layer(Layer::MeanHeight).iter().all(|z| z.is_finite()));
    // Dense on the left half, sparse on the right: the split shows in the classes.
    let pts: Vec<[f32; 3]> = grid_points(0.0625, |_, _| 0.0)
        .into_iter()
        .enumerate()
        .filter(|(i, p)| p[0] < 0.0 || i % 8 == 0)
        .map(|(_, p)| p)
        .collect();
    let map = map_of(params, &pts);
    let g = *map.geometry();
    for row in 0..g.rows {
        assert_eq!(map.class(0, row), CellClass::Safe);
        assert_eq!(map.class(g.cols - 1, row), CellClass::Unknown);
    }
    // No points at all: everything unknown, nothing binned.
    let map = map_of(TerrainParams::default(), &[]);
    assert_eq!(map.class_counts().unknown, map.geometry().len());
    assert_eq!(map.points_binned(), 0);
}

/// Camera-frame point of a ground point for a camera `height_m` up, pitched down by
/// `tilt_deg`, written independently of [`GroundFromCamera`]: level camera (x, H − z, y),
/// then the standard rotation about the camera x axis by the tilt.
fn camera_from_ground(p: [f32; 3], height_m: f32, tilt_deg: f32) -> [f32; 3] {
    let level = [p[0], height_m - p[2], p[1]];
    let (s, c) = tilt_deg.to_radians().sin_cos();
    [
        level[0],
        level[1] * c - level[2] * s,
        level[1] * s + level[2] * c,
    ]
}

#[test]
fn tilted_camera_sees_a_flat_floor_as_flat() {
    let (height_m, tilt_deg) = (1.44f32, 20.0f32);
    let floor = grid_points(0.0625, |_, _| 0.0);
    let in_camera: Vec<[f32; 3]> = floor
        .iter()
        .map(|&p| camera_from_ground(p, height_m, tilt_deg))
        .collect();
    // The floor in front is below the optical axis (positive camera y) near the robot.
    assert!(in_camera.iter().any(|p| p[1] > 0.5));
    let to_ground =
        GroundFromCamera::from_height_tilt(f64::from(height_m), f64::from(tilt_deg)).unwrap();
    let back: Vec<[f32; 3]> = in_camera.iter().map(|&p| to_ground.apply_f32(p)).collect();
    let map = map_of(TerrainParams::default(), &back);
    assert_eq!(map.class_counts().safe, map.geometry().len());
    assert!(map.layer(Layer::Slope).iter().all(|&s| s < 0.05));
    assert!(map.layer(Layer::MeanHeight).iter().all(|&z| z.abs() < 1e-3));
    // The wrong tilt makes the floor a ramp of the tilt error: the test can fail.
    let wrong = GroundFromCamera::from_height_tilt(f64::from(height_m), 0.0).unwrap();
    let tilted: Vec<[f32; 3]> = in_camera.iter().map(|&p| wrong.apply_f32(p)).collect();
    let map = map_of(TerrainParams::default(), &tilted);
    let slopes: Vec<f32> = map
        .layer(Layer::Slope)
        .iter()
        .copied()
        .filter(|s| s.is_finite())
        .collect();
    assert!(!slopes.is_empty());
    assert!(
        slopes.iter().all(|s| (s - tilt_deg).abs() < 0.1),
        "{:?}",
        &slopes[..3]
    );
}

#[test]
fn mapper_reuse_gives_the_same_map_as_a_fresh_mapper() {
    let bumpy = grid_points(0.05, |x, y| 0.1 * (x * 2.0).sin() + 0.05 * (y * 3.0).cos());
    let flat = grid_points(0.0625, |_, _| 0.0);
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    mapper.map(&flat);
    let reused = mapper.map(&bumpy).clone();
    let fresh = map_of(TerrainParams::default(), &bumpy);
    for l in Layer::ALL {
        let (a, b) = (reused.layer(l), fresh.layer(l));
        assert!(
            a.iter()
                .zip(b)
                .all(|(x, y)| x == y || (x.is_nan() && y.is_nan())),
            "{l:?}"
        );
    }
    assert_eq!(reused.classes(), fresh.classes());
}

#[test]
fn roughness_is_the_rms_residual_of_the_patch_plane() {
    // A checkerboard of ±a about a tilted plane: residual RMS = a, slope = the plane's.
    let a = 0.01f32;
    let t = 5f32.to_radians().tan();
    let pts = grid_points(0.03125, |x, y| {
        let k = ((x / 0.03125).floor() as i64 + (y / 0.03125).floor() as i64) & 1;
        y * t + if k == 0 { a } else { -a }
    });
    let params = TerrainParams {
        max_step_m: 10.0,
        ..TerrainParams::default()
    };
    let map = map_of(params, &pts);
    let g = *map.geometry();
    let (col, row) = (g.cols / 2, g.rows / 2);
    let rough = map.value(Layer::Roughness, col, row);
    assert!((rough - a).abs() < 0.1 * a, "roughness {rough}");
    assert!((map.value(Layer::Slope, col, row) - 5.0).abs() < 0.2);
    let expected = 1.0 - (a / TerrainParams::default().max_roughness_m).max(5.0 / 20.0);
    assert!((map.value(Layer::Goodness, col, row) - expected).abs() < 0.05);
}

#[test]
fn a_single_outlier_point_is_a_step_for_extremes_but_not_for_means() {
    use parallax_terrain::StepFrom;
    let mut pts = grid_points(0.0625, |_, _| 0.0);
    // One stray point 0.3 m up at (0.3, 5.3) among 4 good ones in its cell.
    pts.push([0.3, 5.3, 0.3]);
    let g = *TerrainMapper::new(TerrainParams::default())
        .unwrap()
        .geometry();
    let (col, row) = g.cell_of(0.3, 5.3).unwrap();
    let extremes = map_of(
        TerrainParams {
            step_from: StepFrom::PointExtremes,
            ..TerrainParams::default()
        },
        &pts,
    );
    assert_eq!(extremes.class(col, row), CellClass::Unsafe);
    // Cell means are the default.
    assert_eq!(TerrainParams::default().step_from, StepFrom::CellMeans);
    let means = map_of(
        TerrainParams {
            step_from: StepFrom::CellMeans,
            ..TerrainParams::default()
        },
        &pts,
    );
    // The outlier lifts its cell mean by 0.06 m (step hazard 0.3) and the patch
    // roughness to ~0.03 m (hazard ~0.4): still safe.
    let step = means.value(Layer::Step, col, row);
    assert!((step - 0.06).abs() < 1e-3, "step {step}");
    assert_eq!(means.class(col, row), CellClass::Safe);
    // A real 0.3 m box several cells wide is unsafe either way.
    let boxed = grid_points(0.0625, |x, y| {
        if (0.0..1.0).contains(&x) && (5.0..6.0).contains(&y) {
            0.3
        } else {
            0.0
        }
    });
    for step_from in [StepFrom::PointExtremes, StepFrom::CellMeans] {
        let map = map_of(
            TerrainParams {
                step_from,
                ..TerrainParams::default()
            },
            &boxed,
        );
        let (c, r) = g.cell_of(0.03, 5.5).unwrap();
        assert_eq!(map.class(c, r), CellClass::Unsafe, "{step_from:?}");
    }
}

#[test]
fn the_median_reference_step_sees_a_box_from_the_ground_and_half_a_ramp() {
    use parallax_terrain::StepFrom;
    let params = TerrainParams {
        step_from: StepFrom::MedianReference,
        ..TerrainParams::default()
    };
    let g = *TerrainMapper::new(params.clone()).unwrap().geometry();
    // A 0.3 m box: from the ground (the patch median at its edge) up to the box is 0.3 m.
    let boxed = grid_points(0.0625, |x, y| {
        if (0.0..1.0).contains(&x) && (5.0..6.0).contains(&y) {
            0.3
        } else {
            0.0
        }
    });
    let map = map_of(params.clone(), &boxed);
    let (c, r) = g.cell_of(0.03, 5.5).unwrap();
    assert_eq!(map.class(c, r), CellClass::Unsafe);
    assert!((map.value(Layer::Step, c, r) - 0.3).abs() < 1e-4);
    // Flat ground far from the box: no step.
    let (c, r) = g.cell_of(-2.0, 3.0).unwrap();
    assert!(map.value(Layer::Step, c, r).abs() < 1e-6);
    // A uniform 0.1 m-per-cell ramp along y: max − min over the 5-cell patch is 0.4 m,
    // from the median (the centre) to either end 0.2 m.
    let ramp = map_of(params, &grid_points(0.0625, |_, y| 0.8 * y));
    let (c, r) = g.cell_of(0.0, 5.0).unwrap();
    let step = ramp.value(Layer::Step, c, r);
    assert!((step - 0.2).abs() < 0.01, "{step}");
}
