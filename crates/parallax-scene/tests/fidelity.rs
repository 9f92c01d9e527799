//! The fidelity scorer: a map built from the ground-truth disparity must find every
//! obstacle within its known range and raise no false alarm there; a map from the
//! matcher at lower resolution must know less.

use parallax_scene::fidelity::{study_scene, DisparitySource, FidelityConfig, SizeSpec};
use parallax_scene::{render_scene, SceneParams};

fn scene(seed: u64) -> parallax_scene::Scene {
    render_scene(&SceneParams {
        seed,
        width: 320,
        height: 240,
        rocks: 20,
        supersample: 1,
        grid_cell_m: 0.02,
        grid_forward_m: 10.5,
        grid_half_width_m: 5.0,
        ..SceneParams::default()
    })
    .unwrap()
}

#[test]
fn map_from_gt_disparity_has_full_recall_and_no_false_alarms() {
    let mut eligible = 0;
    for seed in [21, 22] {
        let s = scene(seed);
        let cfg = FidelityConfig {
            sizes: vec![SizeSpec::Factor(1)],
            source: DisparitySource::GroundTruth,
            ..FidelityConfig::default()
        };
        let study = study_scene(&s, &cfg).unwrap();
        assert_eq!(study.results.len(), 2);
        for r in &study.results {
            assert!(r.known_range_m >= 4.0, "{r:?}");
            eligible += r.eligible_rocks;
            if r.eligible_rocks > 0 {
                assert_eq!(r.recall, Some(1.0), "seed {seed} cell {}: {r:?}", r.cell_m);
            }
            assert_eq!(
                r.false_alarm_rate,
                Some(0.0),
                "seed {seed} cell {}",
                r.cell_m
            );
            assert!(r.predicted_detection_range_m > 0.0);
        }
    }
    assert!(
        eligible > 0,
        "no rock >= 20 cm within range: the test checks nothing"
    );
}

#[test]
fn lower_resolution_knows_less_terrain() {
    let s = scene(23);
    let cfg = FidelityConfig {
        sizes: vec![SizeSpec::Factor(1), SizeSpec::Factor(4)],
        cells_m: vec![0.125],
        ..FidelityConfig::default()
    };
    let study = study_scene(&s, &cfg).unwrap();
    let full = &study.results[0];
    let quarter = &study.results[1];
    assert_eq!((full.width, quarter.width), (320, 80));
    assert!(
        full.known_range_m > quarter.known_range_m,
        "{} vs {}",
        full.known_range_m,
        quarter.known_range_m
    );
    assert!(full.known_cells > quarter.known_cells);
    assert!(
        full.disparity_noise_px.unwrap() < 1.0,
        "{:?}",
        full.disparity_noise_px
    );
}
