//! The paper's stereo benchmark (Section 5.1, Table 2): each stage of the instrumented
//! engine (`rectify`, `disparity`, `point_cloud`) and the terrain mapper run on one pair at
//! several sizes (made by decimation, as the paper made 160x120 and 80x60 from 320x240),
//! reduced by `parallax-bench`'s 100-best harness.

use std::path::Path;

use parallax_bench::{
    BenchReport, DensityResult, Harness, ImageSize, MachineInfo, SizeSpec, StageSample,
    STAGE_TERRAIN,
};
use parallax_geometry::GroundPose;
use parallax_image::{decimate_gray, decimation_steps};
use parallax_matcher::MatcherParams;
use parallax_stereo::instrument::time_stage;
use parallax_stereo::{EngineConfig, StereoCalibration, StereoEngine, StereoPair};
use parallax_terrain::{TerrainMapper, TerrainParams};

use crate::LabError;

/// The sizes benchmarked on the built-in scene (the paper's 320x240 and its decimations,
/// plus 640x480).
pub const BUILTIN_SIZES: &str = "640x480,320x240,160x120,80x60";
/// The built-in scene is rendered at this size (or at the largest requested, if larger).
pub const BUILTIN_RENDER_SIZE: ImageSize = ImageSize {
    width: 640,
    height: 480,
};
/// The pose of an image pair whose pose is not given, and of the built-in scene where its
/// calibration says none: Hyperion's camera height (SPEC: H = 1.44 m) and the built-in
/// scene's pitch.
pub const DEFAULT_POSE: GroundPose = GroundPose {
    camera_height_m: parallax_scene::HYPERION_CAMERA_HEIGHT_M,
    tilt_deg: parallax_scene::DEFAULT_TILT_DEG,
};

/// The full-size input of a benchmark: the pair, what it is, and its ground pose.
pub struct BenchInput {
    pub pair: StereoPair,
    pub description: String,
    pub pose: GroundPose,
}

impl BenchInput {
    /// The built-in rock field, rendered at [`BUILTIN_RENDER_SIZE`] (or the largest of
    /// `specs`, if larger); its calibration is given as a raw pinhole pair, so `rectify`
    /// computes and applies the remap tables a real camera needs.
    pub fn builtin(specs: &[SizeSpec]) -> Result<Self, LabError> {
        let render = specs
            .iter()
            .filter_map(|s| match s {
                SizeSpec::Fixed(size) => Some(*size),
                SizeSpec::Native | SizeSpec::Factor(_) => None,
            })
            .filter(|s| {
                s.width > BUILTIN_RENDER_SIZE.width || s.height > BUILTIN_RENDER_SIZE.height
            })
            .max_by_key(|s| s.pixels())
            .unwrap_or(BUILTIN_RENDER_SIZE);
        let scene =
            parallax_scene::builtin_scene(render.width, render.height).map_err(|source| {
                LabError::SceneAt {
                    what: format!("cannot render the built-in scene at {render}"),
                    source,
                }
            })?;
        let c = &scene.calib;
        let geometry = c.rectified_geometry();
        let mut calibration = StereoCalibration::from_geometry(&geometry, "built-in scene");
        calibration.rectified = false;
        let pose = GroundPose {
            camera_height_m: c.camera_height_m.unwrap_or(DEFAULT_POSE.camera_height_m),
            tilt_deg: c.tilt_deg.unwrap_or(DEFAULT_POSE.tilt_deg),
        };
        Ok(Self {
            pair: StereoPair {
                name: scene.name.clone(),
                left: scene.left,
                right: scene.right,
                calibration: Some(calibration),
                left_path: None,
                right_path: None,
            },
            description: format!(
                "built-in rock-field scene ({render}, seed {})",
                parallax_scene::builtin_params(render.width, render.height).seed
            ),
            pose,
        })
    }

    /// A pair of image files with an optional calibration and the camera's ground pose
    /// (validated here, before any work).
    pub fn files(
        left: &Path,
        right: &Path,
        calibration: Option<&StereoCalibration>,
        pose: GroundPose,
    ) -> Result<Self, LabError> {
        pose.validate()?;
        let pair = parallax_stereo::source::load_pair(left, right, calibration, 1)?;
        Ok(Self {
            description: format!("{} + {}", left.display(), right.display()),
            pair,
            pose,
        })
    }

    /// The input's own size.
    pub fn native_size(&self) -> ImageSize {
        ImageSize::new(self.pair.left.width(), self.pair.left.height())
    }

    /// Each distinct requested size with its decimation factor from the native size.
    pub fn sizes(&self, specs: &[SizeSpec]) -> Result<Vec<(ImageSize, usize)>, LabError> {
        let native = self.native_size();
        let mut sizes: Vec<(ImageSize, usize)> = Vec::new();
        for spec in specs {
            let factor = spec
                .decimation_factor_from(native)
                .ok_or_else(|| LabError::Size {
                what: format!(
                    "size {spec} cannot be made from the {native} input ({}) by decimating by a power of two",
                    self.description
                ),
            })?;
            let size = ImageSize::new(native.width / factor, native.height / factor);
            if !sizes.iter().any(|(s, _)| *s == size) {
                sizes.push((size, factor));
            }
        }
        Ok(sizes)
    }
}

/// Decimates the pair and its calibration by a power of two, in steps the image and
/// calibration code support.
pub fn decimate_pair(pair: &StereoPair, factor: usize) -> Result<StereoPair, LabError> {
    let mut out = pair.clone();
    let steps = decimation_steps(factor).ok_or_else(|| LabError::Size {
        what: format!("decimation factor {factor} is not a power of two"),
    })?;
    for step in steps {
        out.left = decimate_gray(&out.left, step)?;
        out.right = decimate_gray(&out.right, step)?;
        out.calibration = out
            .calibration
            .map(|c| c.scaled(step))
            .transpose()
            .map_err(parallax_stereo::StereoError::from)?;
    }
    Ok(out)
}

/// One frame through the engine and the mapper; records the timings when given a harness.
/// Returns the frame's density: the fraction of pixels with a valid disparity.
pub fn run_once(
    engine: &mut StereoEngine,
    mapper: &mut TerrainMapper,
    pair: &StereoPair,
    size: ImageSize,
    harness: Option<&mut Harness>,
) -> Result<f64, LabError> {
    let frame = engine.process(pair).map_err(|source| LabError::StereoAt {
        what: format!("stereo engine at {size}"),
        source,
    })?;
    let mut timings = frame.timings;
    if let Some(cloud) = &frame.cloud {
        let (classes, timing) =
            time_stage(STAGE_TERRAIN, || mapper.map(&cloud.points).class_counts());
        std::hint::black_box(classes);
        timings.push(timing);
    }
    if let Some(harness) = harness {
        for t in &timings {
            harness.record(
                size,
                &t.stage,
                StageSample {
                    ms: t.wall_ms(),
                    cycles: t.cycles,
                },
            );
        }
    }
    Ok(parallax_stereo::diagnose::valid_fraction(&frame.disparity))
}

/// Runs `runs` timed frames (after one untimed warm-up that builds the remap tables and
/// buffers) per size of `input`; `on_run` is called after each timed frame with the size.
pub fn benchmark(
    input: &BenchInput,
    sizes: &[(ImageSize, usize)],
    matcher: &MatcherParams,
    runs: usize,
    mut on_run: impl FnMut(ImageSize),
) -> Result<BenchReport, LabError> {
    if runs == 0 {
        return Err(LabError::Setting {
            field: "runs",
            value: runs.to_string(),
            expected: "at least 1 (the paper used 100)".into(),
        });
    }
    let threads = if matcher.threads == 0 {
        rayon::current_num_threads()
    } else {
        matcher.threads
    };
    let machine = MachineInfo::detect();
    let mut harness = Harness::new();
    let mut density = Vec::with_capacity(sizes.len());
    for &(size, factor) in sizes {
        let pair = decimate_pair(&input.pair, factor).map_err(|e| LabError::Context {
            what: format!("cannot decimate {} to {size}", input.description),
            source: Box::new(e),
        })?;
        let config = EngineConfig {
            matcher: matcher.clone(),
            ground: Some(input.pose),
            cloud_intensity: false,
            ..EngineConfig::default()
        };
        let mut engine = StereoEngine::new(config).map_err(|source| LabError::StereoAt {
            what: "matcher options".into(),
            source,
        })?;
        engine
            .check_disparity_range(size.width)
            .map_err(|source| LabError::StereoAt {
                what: format!("at {size}"),
                source,
            })?;
        let mut mapper = TerrainMapper::new(TerrainParams::default())?;
        // the warm-up frame gives the density: the matcher is deterministic, every frame alike
        let valid_fraction = run_once(&mut engine, &mut mapper, &pair, size, None)?;
        density.push(DensityResult {
            size: size.to_string(),
            columns: size.width,
            rows: size.height,
            valid_fraction,
        });
        for _ in 0..runs {
            run_once(&mut engine, &mut mapper, &pair, size, Some(&mut harness))?;
            on_run(size);
        }
    }
    Ok(BenchReport {
        machine,
        runs,
        threads,
        input: Some(serde_json::json!({
            "source": input.description,
            "native_size": input.native_size().to_string(),
            "matcher": matcher,
            "ground_pose": input.pose,
            "terrain": TerrainParams::default(),
            "decimation": "box average by powers of two from the native size",
        })),
        results: harness.results(),
        algorithm: serde_json::to_value(matcher.algorithm)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string)),
        density,
    })
}
