//! The fidelity scorer: a map built from the ground-truth disparity must find every
//! obstacle within its known range and raise no false alarm there; a map from the
//! matcher at lower resolution must know less.

use parallax_bench::SizeSpec;
use parallax_lab::fidelity::{study_scene, summarize, DisparitySource, FidelityConfig};
use parallax_scene::{render_scene, SceneParams};
use parallax_terrain::{StepFrom, TerrainParams};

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
        // The exact disparity samples the ground unevenly (dense on rock faces turned to
        // the camera), so cell *means* near a rock differ from the uniform heightGT's; the
        // point extremes do not, which makes this the scorer's exact self-check.
        let cfg = FidelityConfig {
            sizes: vec![SizeSpec::Factor(1)],
            source: DisparitySource::GroundTruth,
            terrain: TerrainParams {
                step_from: StepFrom::PointExtremes,
                ..TerrainParams::default()
            },
            ..FidelityConfig::default()
        };
        let study = study_scene(&s, &cfg).unwrap();
        assert_eq!(study.results.len(), 2);
        for r in &study.results {
            let s = &r.score;
            assert!(s.known_range_m >= 4.0, "{r:?}");
            eligible += s.eligible_rocks;
            if s.eligible_rocks > 0 {
                assert_eq!(s.recall, Some(1.0), "seed {seed} cell {}: {r:?}", r.cell_m);
            }
            assert_eq!(
                s.false_alarm_rate,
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
        full.score.known_range_m > quarter.score.known_range_m,
        "{} vs {}",
        full.score.known_range_m,
        quarter.score.known_range_m
    );
    assert!(full.score.known_cells > quarter.score.known_cells);
    assert!(
        full.disparity_noise_px.unwrap() < 1.0,
        "{:?}",
        full.disparity_noise_px
    );
}

/// The keys of one `results` entry of `parallax fidelity --json` (serde_json sorts them).
const RESULT_KEYS: [&str; 26] = [
    "acuity_detection_range_m",
    "acuity_known_range_m",
    "baseline_m",
    "by_range",
    "camera_height_m",
    "cell_m",
    "density",
    "detected_rocks",
    "detection_range_is_lower_bound",
    "disparity_noise_px",
    "eligible_cells",
    "eligible_rocks",
    "false_alarm_rate",
    "focal_px",
    "fov_deg",
    "height",
    "known_cells",
    "known_range_m",
    "measured_detection_range_m",
    "predicted_detection_range_m",
    "recall",
    "reference",
    "rocks_seen",
    "scene",
    "size",
    "width",
];

#[test]
fn results_keep_their_json_keys_and_the_summary_pools_them() {
    let s = scene(24);
    let cfg = FidelityConfig {
        sizes: vec![
            SizeSpec::parse("160x120").unwrap(),
            SizeSpec::parse("/1").unwrap(),
        ],
        source: DisparitySource::GroundTruth,
        ..FidelityConfig::default()
    };
    let study = study_scene(&s, &cfg).unwrap();
    assert_eq!(study.results.len(), 4);
    assert_eq!(study.results[0].size, "160x120");
    assert_eq!(study.results[2].size, "320x240");
    let value = serde_json::to_value(&study.results[0]).unwrap();
    let keys: Vec<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(keys, RESULT_KEYS);
    let back: parallax_lab::fidelity::FidelityResult = serde_json::from_value(value).unwrap();
    assert_eq!(back, study.results[0]);

    let summary = summarize(&study.results);
    let order: Vec<(&str, f64)> = summary
        .iter()
        .map(|g| (g.size.as_str(), g.cell_m))
        .collect();
    assert_eq!(
        order,
        [
            ("320x240", 0.125),
            ("320x240", 0.25),
            ("160x120", 0.125),
            ("160x120", 0.25)
        ]
    );
    for (g, r) in summary.iter().zip([2, 3, 0, 1].map(|i| &study.results[i])) {
        assert_eq!(g.scenes, 1);
        assert_eq!(g.mean_known_range_m, r.score.known_range_m);
        assert_eq!(g.eligible_rocks, r.score.eligible_rocks);
        assert_eq!(g.pooled_recall, r.score.recall);
        assert_eq!(g.predicted_detection_range_m, r.predicted_detection_range_m);
    }
}

#[test]
fn a_size_that_is_no_decimation_names_itself_and_the_scene() {
    let s = scene(25);
    let cfg = FidelityConfig {
        sizes: vec![SizeSpec::parse("300x200").unwrap()],
        source: DisparitySource::GroundTruth,
        ..FidelityConfig::default()
    };
    let err = study_scene(&s, &cfg).err().unwrap().to_string();
    assert!(
        err.contains("300x200") && err.contains("320x240 scene"),
        "{err}"
    );
}

#[test]
fn figures_are_written_as_png() {
    let s = scene(26);
    let cfg = FidelityConfig {
        sizes: vec![SizeSpec::Factor(2)],
        cells_m: vec![0.25],
        source: DisparitySource::GroundTruth,
        ..FidelityConfig::default()
    };
    let study = study_scene(&s, &cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps.png");
    let recall = dir.path().join("recall.png");
    parallax_lab::fidelity::figures::write_scene_maps(&study.maps, &maps).unwrap();
    parallax_lab::fidelity::figures::write_recall_plot(
        &study.results,
        0.25,
        "Parallax block matching disparity",
        &recall,
    )
    .unwrap();
    for path in [maps, recall] {
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{}", path.display());
    }
}
