//! The engine's three stages and timings, and the dataset sources on shared/data.

use parallax_geometry::GroundPose;
use parallax_image::testdata::shared_data_or_skip;
use parallax_image::{GrayImage, Image};
use parallax_matcher::MatcherParams;
use parallax_stereo::instrument::{STAGE_DISPARITY, STAGE_POINT_CLOUD, STAGE_RECTIFY};
use parallax_stereo::{
    DatasetSource, EngineConfig, RectifiedGeometry, StereoCalibration, StereoEngine, StereoPair,
    StereoSource,
};

const SHIFT_PX: usize = 5;

fn pair(calibrated: bool) -> StereoPair {
    let texture = |x: usize, y: usize| ((x * 7919 + y * 104729) ^ (x * y * 31)) as u8;
    let left: GrayImage = Image::from_fn(80, 48, |x, y| texture(x + 500, y));
    let right: GrayImage = Image::from_fn(80, 48, |x, y| texture(x + 500 + SHIFT_PX, y));
    let g = RectifiedGeometry {
        width: 80,
        height: 48,
        f_px: 200.0,
        fy_px: 200.0,
        cx_px: 40.0,
        cy_px: 24.0,
        doffs_px: 0.0,
        baseline_m: 0.1,
    };
    StereoPair {
        name: "synthetic".into(),
        left,
        right,
        calibration: calibrated.then(|| StereoCalibration::from_geometry(&g, "test")),
        left_path: None,
        right_path: None,
    }
}

fn config() -> EngineConfig {
    EngineConfig {
        matcher: MatcherParams {
            correlation_window_size: 7,
            disparity_range: 16,
            ..MatcherParams::default()
        },
        ..EngineConfig::default()
    }
}

#[test]
fn process_runs_three_timed_stages_and_reprojects() {
    let mut engine = StereoEngine::new(config()).unwrap();
    let frame = engine.process(&pair(true)).unwrap();
    let stages: Vec<&str> = frame.timings.iter().map(|t| t.stage.as_str()).collect();
    assert_eq!(stages, [STAGE_RECTIFY, STAGE_DISPARITY, STAGE_POINT_CLOUD]);
    assert!(frame.timings.iter().all(|t| t.wall_ns > 0));
    assert_eq!(frame.disparity.get(40, 24), SHIFT_PX as f32);
    let cloud = frame.cloud.unwrap();
    let p = cloud.points[24 * 80 + 40];
    assert!((p[2] - 200.0 * 0.1 / SHIFT_PX as f32).abs() < 1e-5, "{p:?}");
    // Uncalibrated: no cloud stage.
    let frame = engine.process(&pair(false)).unwrap();
    assert_eq!(frame.timings.len(), 2);
    assert!(frame.cloud.is_none());
}

#[test]
fn ground_pose_moves_the_cloud_into_the_ground_frame() {
    let mut cfg = config();
    cfg.ground = Some(GroundPose {
        camera_height_m: 2.0,
        tilt_deg: 0.0,
    });
    let frame = StereoEngine::new(cfg)
        .unwrap()
        .process(&pair(true))
        .unwrap();
    let p = frame.cloud.unwrap().points[24 * 80 + 40];
    assert!(
        (p[1] - 4.0).abs() < 1e-5 && (p[2] - 2.0).abs() < 1e-5,
        "{p:?}"
    );
}

#[test]
fn dataset_sources_find_middlebury_eth3d_and_kitti() {
    for (dir, min_pairs, calibrated) in [
        ("middlebury2003", 2, false),
        ("middlebury2001", 2, false),
        ("eth3d_two_view_training/two_view_training", 14, true),
        ("kitti2012_000070", 1, true),
        ("kitti2015_3frames", 6, false),
    ] {
        let Some(path) = shared_data_or_skip(dir) else {
            return;
        };
        let pairs = DatasetSource::discover(&path).unwrap();
        assert!(pairs.len() >= min_pairs, "{dir}: {} pairs", pairs.len());
        assert_eq!(pairs[0].calibration_path().is_some(), calibrated, "{dir}");
    }
    let Some(kitti) = shared_data_or_skip("kitti2012_000070") else {
        return;
    };
    let mut src = DatasetSource::open(&kitti, 2).unwrap();
    let p = src.next_pair().unwrap().unwrap();
    assert_eq!((p.left.width(), p.left.height()), (620, 188));
    let c = p.calibration.unwrap();
    assert!((c.left.fx_px() - 718.856 / 2.0).abs() < 1e-9);
    assert_eq!(c.image_size.unwrap().width, 620);
    assert!(src.next_pair().is_none());
}

/// `process_into` fills reused buffers with what `process` returns, bit for bit, frame
/// after frame (an uncalibrated pair between two calibrated ones, the ground frame).
#[test]
fn process_into_reused_buffers_equals_process() {
    let mut cfg = config();
    cfg.ground = Some(GroundPose {
        camera_height_m: 1.0,
        tilt_deg: 10.0,
    });
    let mut engine = StereoEngine::new(cfg).unwrap();
    let mut out = parallax_stereo::FrameBuffers::default();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for calibrated in [true, false, true] {
        let p = pair(calibrated);
        engine.process_into(&p, &mut out).unwrap();
        let frame = engine.process(&p).unwrap();
        assert_eq!(bits(out.disparity.data()), bits(frame.disparity.data()));
        assert_eq!(out.rectified.left, frame.rectified.left);
        assert_eq!(out.geometry, frame.geometry);
        assert_eq!(out.has_cloud, frame.cloud.is_some());
        if let Some(cloud) = frame.cloud {
            let flat = |c: &[[f32; 3]]| bits(&c.iter().flatten().copied().collect::<Vec<_>>());
            assert_eq!(flat(&out.cloud.points), flat(&cloud.points));
            assert_eq!(out.cloud.intensity, cloud.intensity);
            assert_eq!(out.cloud.frame, cloud.frame);
        }
    }
}
