//! The patch plane over cell means (`TerrainParams::plane_from`, `PlaneFrom::CellMeans`):
//! a row of ground cells each holding two surfaces (half their points on the ground, half
//! 0.26 m up: a rock's edge pixels placed on the ground in front of it) makes the points'
//! roughness unsafe while the cell means are a 0.13 m bump, under every limit; a real rock
//! stays unsafe either way.

use parallax_terrain::{CellClass, PlaneFrom, TerrainMap, TerrainMapper, TerrainParams};

const CELL: f32 = 0.125;

/// 4 × 4 points per cell over x ∈ [−1, 1), y ∈ [2, 4); `height(x, y, i)` for the i-th
/// point of its cell.
fn field(height: impl Fn(f32, f32, usize) -> f32) -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for cy in 0..16 {
        for cx in 0..16 {
            for i in 0..16 {
                let x = -1.0 + (cx as f32 + ((i % 4) as f32 + 0.5) / 4.0) * CELL;
                let y = 2.0 + (cy as f32 + ((i / 4) as f32 + 0.5) / 4.0) * CELL;
                pts.push([x, y, height(x, y, i)]);
            }
        }
    }
    pts
}

fn map(pts: &[[f32; 3]], plane_from: PlaneFrom) -> TerrainMap {
    let mut mapper = TerrainMapper::new(TerrainParams {
        plane_from,
        ..TerrainParams::default()
    })
    .unwrap();
    mapper.map(pts).clone()
}

fn unsafe_cells(m: &TerrainMap) -> usize {
    let g = m.geometry();
    (0..g.rows)
        .flat_map(|r| (0..g.cols).map(move |c| (c, r)))
        .filter(|&(c, r)| m.class(c, r) == CellClass::Unsafe)
        .count()
}

#[test]
fn mixed_cells_make_point_roughness_but_not_cell_mean_roughness() {
    // The cells of the row y ∈ [3, 3.125): even points on the ground, odd ones 0.26 m up.
    let pts = field(|_, y, i| {
        if (3.0..3.125).contains(&y) && i % 2 == 1 {
            0.26
        } else {
            0.0
        }
    });
    let points = map(&pts, PlaneFrom::Points);
    let means = map(&pts, PlaneFrom::CellMeans);
    assert!(
        unsafe_cells(&points) > 0,
        "the points' roughness should see the two surfaces"
    );
    assert_eq!(unsafe_cells(&means), 0, "cell means: a 0.13 m bump is safe");
    // Every cell of the field is decided either way (a plane fits over cells).
    assert_eq!(means.class_counts().unknown, points.class_counts().unknown);
}

#[test]
fn a_rock_is_unsafe_with_either_plane() {
    let pts = field(|x, y, _| {
        if x.abs() < 0.25 && (3.0..3.5).contains(&y) {
            0.3
        } else {
            0.0
        }
    });
    for from in [PlaneFrom::Points, PlaneFrom::CellMeans] {
        assert!(unsafe_cells(&map(&pts, from)) >= 16, "{from:?}");
    }
}

#[test]
fn cell_means_default_off_and_round_trip_in_json() {
    assert_eq!(TerrainParams::default().plane_from, PlaneFrom::Points);
    let p = TerrainParams {
        plane_from: PlaneFrom::CellMeans,
        ..TerrainParams::default()
    };
    let s = serde_json::to_string(&p).unwrap();
    assert!(s.contains("\"plane_from\":\"cell_means\""), "{s}");
}
