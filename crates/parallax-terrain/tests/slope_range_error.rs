//! The slope range error (`TerrainParams::slope_range_error`) on a noisy single frame:
//! flat ground stays clear, a rock of h_obs and more is still found, and a rock whose
//! front the sensor saw one cell nearer than it is (a range error on its flank) is not
//! turned into an obstacle in front of it.

mod common;
use common::{stereo_map, stereo_noise};

use parallax_terrain::{
    CellClass, HeightVariance, StereoHeightNoise, TerrainMap, TerrainMapper, TerrainParams,
};

/// A deterministic standard normal (Box-Muller on an LCG).
struct Normal(u64);
impl Normal {
    fn uniform(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32 + 0.5) / (1u64 << 24) as f32
    }
    fn next(&mut self) -> f32 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
}

fn noise() -> StereoHeightNoise {
    stereo_noise(500.0, 0.3, 0.5)
}

/// Points every 3 cm over x ∈ [−2, 2], y ∈ [2, 6] on the surface `h`, each cell's points
/// moved together by one draw of the model's σ there (errors shared within a cell).
fn cloud(h: impl Fn(f32, f32) -> f32, seed: u64) -> Vec<[f32; 3]> {
    let n = noise();
    let mut g = Normal(seed);
    let cell_error: Vec<f32> = (0..32 * 32).map(|_| g.next()).collect();
    let mut pts = Vec::new();
    for i in 0..134 {
        for j in 0..134 {
            let (x, y) = (-2.0 + i as f32 * 0.03, 2.0 + j as f32 * 0.03);
            let z = h(x, y);
            let s = n.height_sigma_m([x, y, z]);
            let c = (((x + 2.0) / 0.125) as usize).min(31) * 32
                + (((y - 2.0) / 0.125) as usize).min(31);
            pts.push([x, y, z + s * cell_error[c]]);
        }
    }
    pts
}

fn mapped(pts: &[[f32; 3]]) -> TerrainMap {
    let params = TerrainParams {
        slope_range_error: true,
        uncertainty_sigmas: 1.25,
        undecided_fraction: 0.4,
        // this option alone: the round-7 defaults' other single-frame options off
        position_sigmas: 0.0,
        cell_scatter: false,
        min_count_fraction: 0.0,
        edge_smear_px: 0.0,
        ..TerrainParams::default()
    };
    stereo_map(pts, params, &noise())
}

fn unsafe_in(map: &TerrainMap, x: (f32, f32), y: (f32, f32)) -> (usize, usize) {
    let g = map.geometry();
    let (mut bad, mut known) = (0, 0);
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (cx, cy) = g.cell_centre(col, row);
            if cx < x.0 || cx > x.1 || cy < y.0 || cy > y.1 {
                continue;
            }
            match map.class(col, row) {
                CellClass::Unknown => {}
                CellClass::Unsafe => {
                    bad += 1;
                    known += 1;
                }
                _ => known += 1,
            }
        }
    }
    (bad, known)
}

#[test]
fn noisy_flat_ground_stays_clear() {
    for seed in 1..4 {
        let map = mapped(&cloud(|_, _| 0.0, seed));
        let (bad, known) = unsafe_in(&map, (-1.7, 1.7), (2.3, 5.7));
        assert!(known > 500, "{known}");
        assert!((bad as f64) < 0.01 * known as f64, "{bad} of {known}");
    }
}

#[test]
fn a_rock_of_0_3_m_at_4_m_is_found() {
    // A dome 0.3 m high, 0.35 m in radius.
    let rock = |x: f32, y: f32| {
        let r2 = (x * x + (y - 4.0) * (y - 4.0)) / (0.35 * 0.35);
        (0.3 * (1.0 - r2)).max(0.0)
    };
    for seed in 1..4 {
        let map = mapped(&cloud(rock, seed));
        assert_eq!(
            map.class_at(0.0, 4.0),
            Some(CellClass::Unsafe),
            "seed {seed}"
        );
    }
}

#[test]
fn a_rock_front_seen_a_cell_nearer_is_not_an_obstacle_in_front_of_it() {
    // A wide, 0.25 m dome at 4.5 m whose front flank the sensor saw 0.125 m nearer: its
    // points there are the true flank moved towards the camera.
    let dome = |x: f32, y: f32| {
        let r2 = (x * x + (y - 4.5) * (y - 4.5)) / (0.7 * 0.7);
        (0.25 * (1.0 - r2)).max(0.0)
    };
    let shifted = |x: f32, y: f32| {
        if y < 4.5 {
            dome(x, y + 0.125)
        } else {
            dome(x, y)
        }
    };
    let pts = cloud(shifted, 7);
    let n = noise();
    let plain = TerrainMapper::new(TerrainParams {
        uncertainty_sigmas: 1.25,
        undecided_fraction: 0.4,
        // this option alone: the round-7 defaults' other single-frame options off
        position_sigmas: 0.0,
        cell_scatter: false,
        min_count_fraction: 0.0,
        edge_smear_px: 0.0,
        ..TerrainParams::default()
    })
    .unwrap()
    .map_with_variance(&pts, HeightVariance::Stereo(&n))
    .unwrap()
    .clone();
    let widened = mapped(&pts);
    // In front of the dome's true foot (y < 3.8) the ground is clear.
    let front = ((-0.5, 0.5), (3.3, 3.75));
    let (with, _) = unsafe_in(&widened, front.0, front.1);
    let (without, _) = unsafe_in(&plain, front.0, front.1);
    assert!(with < without, "with {with}, without {without}");
    eprintln!("unsafe in front: with {with}, without {without}");
    // The dome itself is still an obstacle (its flanks: its top is a gentle cap).
    let (on, _) = unsafe_in(&widened, (-0.9, 0.9), (4.0, 5.3));
    assert!(on > 0, "{on}");
}
