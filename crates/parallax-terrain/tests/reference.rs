//! The fast mapper (summed-area tables, sliding max/min) against the plain definition:
//! for every cell, gather the points of the patch's known cells and fit the plane directly.

use parallax_terrain::{CellClass, Layer, StepFrom, TerrainMapper, TerrainParams};

mod common;
use common::uniform;

/// Deterministic bumpy terrain with rocks, a hole and uneven density.
fn cloud() -> Vec<[f32; 3]> {
    let mut rand = uniform(7);
    let mut pts = Vec::new();
    for _ in 0..60_000 {
        let (x, y) = (rand() * 6.0 - 3.0, rand() * 7.0);
        if (x - 1.0).powi(2) + (y - 4.0).powi(2) < 0.3 {
            continue; // a hole: unknown cells
        }
        let rock = if (x + 1.0).powi(2) + (y - 2.0).powi(2) < 0.09 {
            0.3
        } else {
            0.0
        };
        let z = 0.08 * (x * 1.7).sin() + 0.04 * (y * 2.3).cos() + rock + 0.01 * (rand() - 0.5);
        pts.push([x, y, z]);
    }
    pts
}

#[test]
fn fast_layers_equal_the_direct_definition() {
    let params = TerrainParams {
        cell_m: 0.25,
        width_m: 6.0,
        depth_m: 7.0,
        patch_m: 1.0,
        // The literal definition below takes the step over the points.
        step_from: StepFrom::PointExtremes,
        ..TerrainParams::default()
    };
    let pts = cloud();
    let mut mapper = TerrainMapper::new(params.clone()).unwrap();
    let map = mapper.map(&pts).clone();
    let g = *map.geometry();
    let r = mapper.patch_radius_cells() as i64;
    assert_eq!(r, 2);
    let mut cell_points: Vec<Vec<[f64; 3]>> = vec![Vec::new(); g.len()];
    for p in &pts {
        if let Some(i) = g.index_of(p[0], p[1]) {
            cell_points[i].push(p.map(f64::from));
        }
    }
    let known = |i: usize| cell_points[i].len() >= params.min_points as usize;
    let (mut checked, mut unknown_seen) = (0, 0);
    for row in 0..g.rows as i64 {
        for col in 0..g.cols as i64 {
            let i = (row as usize) * g.cols + col as usize;
            if !known(i) {
                assert_eq!(map.class(col as usize, row as usize), CellClass::Unknown);
                unknown_seen += 1;
                continue;
            }
            let (cx, cy) = g.cell_centre(col as usize, row as usize);
            let (cx, cy) = (f64::from(cx), f64::from(cy));
            let mut patch = Vec::new();
            for rr in (row - r).max(0)..=(row + r).min(g.rows as i64 - 1) {
                for cc in (col - r).max(0)..=(col + r).min(g.cols as i64 - 1) {
                    let j = rr as usize * g.cols + cc as usize;
                    if known(j) {
                        patch.extend(cell_points[j].iter().map(|p| [p[0] - cx, p[1] - cy, p[2]]));
                    }
                }
            }
            // Direct least squares z = a + b x + c y via centred normal equations.
            let n = patch.len() as f64;
            let mean = |k: usize| patch.iter().map(|p| p[k]).sum::<f64>() / n;
            let (mx, my, mz) = (mean(0), mean(1), mean(2));
            let cov = |a: usize, b: usize, ma: f64, mb: f64| {
                patch.iter().map(|p| (p[a] - ma) * (p[b] - mb)).sum::<f64>() / n
            };
            let (sxx, sxy, syy) = (cov(0, 0, mx, mx), cov(0, 1, mx, my), cov(1, 1, my, my));
            let (sxz, syz) = (cov(0, 2, mx, mz), cov(1, 2, my, mz));
            let det = sxx * syy - sxy * sxy;
            let b = (syy * sxz - sxy * syz) / det;
            let c = (sxx * syz - sxy * sxz) / det;
            let sse: f64 = patch
                .iter()
                .map(|p| (p[2] - mz - b * (p[0] - mx) - c * (p[1] - my)).powi(2))
                .sum();
            let slope = (b * b + c * c).sqrt().atan().to_degrees();
            let rough = (sse / n).sqrt();
            let zmax = patch.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
            let zmin = patch.iter().map(|p| p[2]).fold(f64::MAX, f64::min);
            let (cu, ru) = (col as usize, row as usize);
            let got_slope = f64::from(map.value(Layer::Slope, cu, ru));
            let got_rough = f64::from(map.value(Layer::Roughness, cu, ru));
            let got_step = f64::from(map.value(Layer::Step, cu, ru));
            assert!(
                (got_slope - slope).abs() < 1e-3,
                "slope at {col},{row}: {got_slope} vs {slope}"
            );
            assert!(
                (got_rough - rough).abs() < 1e-5,
                "rough at {col},{row}: {got_rough} vs {rough}"
            );
            assert!(
                (got_step - (zmax - zmin)).abs() < 1e-6,
                "step at {col},{row}"
            );
            checked += 1;
        }
    }
    assert!(
        checked > 500 && unknown_seen > 0,
        "checked {checked}, unknown {unknown_seen}"
    );
    // The rock makes some cells unsafe, the gentle ground some safe.
    let c = map.class_counts();
    assert!(c.r#unsafe > 0 && c.safe > 0, "{c:?}");
}
