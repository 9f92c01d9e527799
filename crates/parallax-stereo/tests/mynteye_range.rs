//! The disparity-to-range chain on the raw MYNT EYE pairs: rectify with the factory
//! calibration (calib/mynteye_s.yml), match, and read the range of the car's front
//! face; the measured distances are 1.754 m (pairs 0-2) and 2.820 m (pairs 3-5).

use std::path::Path;

use parallax_image::testdata::shared_data_or_skip;
use parallax_matcher::MatcherParams;
use parallax_stereo::{load_calibration, source::load_pair, EngineConfig, StereoEngine};

/// Allowed relative range error (the 5 %).
const MAX_RELATIVE_ERROR: f64 = 0.05;
/// (pair index, measured range m, car front box x0, x1, y0, y1 in the alpha = 0 rectified image).
const CARS: [(usize, f64, [usize; 4]); 2] = [
    (0, 1.754, [260, 440, 170, 260]),
    (3, 2.820, [295, 435, 190, 245]),
];

#[test]
fn car_ranges_match_the_measured_distances() {
    let Some(shot) = shared_data_or_skip("evision_mynteye_s_raw/shot") else {
        return;
    };
    let calib =
        load_calibration(&[Path::new(env!("CARGO_MANIFEST_DIR")).join("calib/mynteye_s.yml")])
            .unwrap();
    let config = EngineConfig {
        matcher: MatcherParams {
            correlation_window_size: 11,
            disparity_range: 32,
            ..MatcherParams::default()
        },
        alpha: 0.0,
        ..EngineConfig::default()
    };
    let mut engine = StereoEngine::new(config).unwrap();
    for (i, measured_m, [x0, x1, y0, y1]) in CARS {
        let pair = load_pair(
            &shot.join(format!("Limg_{i}.png")),
            &shot.join(format!("Rimg_{i}.png")),
            Some(&calib),
            1,
        )
        .unwrap();
        let frame = engine.process(&pair).unwrap();
        let g = frame.geometry.unwrap();
        let mut d: Vec<f32> = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| frame.disparity.get(x, y))
            .filter(|d| d.is_finite())
            .collect();
        assert!(
            d.len() > 200,
            "pair {i}: only {} valid disparities on the car",
            d.len()
        );
        d.sort_by(f32::total_cmp);
        let median = f64::from(d[d.len() / 2]);
        let range = g.depth_m(median).unwrap();
        let err = (range - measured_m).abs() / measured_m;
        eprintln!(
            "pair {i}: median d {median:.3} px -> {range:.3} m (measured {measured_m} m, {:.1} %)",
            err * 100.0
        );
        assert!(
            err < MAX_RELATIVE_ERROR,
            "pair {i}: {range:.3} m vs {measured_m} m"
        );
        assert_eq!(frame.timings.len(), 3);
        let cloud = frame.cloud.unwrap();
        let p = cloud.points[((y0 + y1) / 2) * cloud.width + (x0 + x1) / 2];
        if p[2].is_finite() {
            assert!(
                (f64::from(p[2]) - measured_m).abs() / measured_m < 0.15,
                "{p:?}"
            );
        }
    }
}
