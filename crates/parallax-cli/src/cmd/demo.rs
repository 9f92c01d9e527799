//! `parallax demo`: the whole story on a built-in rendered scene, end to end.
//!
//! 1. the paper's Hyperion design report (configuration equations, eq. 1-18);
//! 2. a synthetic rock field rendered with exact ground truth (written to disk in the
//!    Middlebury 2014 layout, then read back as any dataset would be);
//! 3. the instrumented stereo engine: rectify → disparity (1/8 px) → point cloud, scored
//!    against the ground-truth disparity;
//! 4. the Stereo Mapper: a 2.5-D terrain map with goodness, drawn green/yellow/red;
//! 5. the stage timings on this machine (best of N, as the paper's Table 2);
//! 6. the design report again, with this machine's measured coefficients.

use parallax_matcher::Algorithm;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use parallax_bench::table2;
use parallax_design::{evaluate, format_report, RobotLoader};
use parallax_geometry::GroundPose;
use parallax_lab::demo::measured_hyperion;
use parallax_lab::disparity_score::errors_against_truth;
use parallax_lab::stereo_bench::{benchmark, BenchInput};
use parallax_stereo::{
    load_calibration, source::load_pair, EngineConfig, StereoCalibration, StereoEngine, StereoPair,
};
use parallax_terrain::{write_map_files, RenderOptions, TerrainMapper, TerrainParams};

use crate::args::matcher::MatcherArgs;

/// The paper's operating width (Table 2: 320x240).
const DEMO_WIDTH: usize = 320;

/// Arguments of `parallax demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Where the scene, the disparity map and the terrain map are written (no cloud file).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Timed repetitions of each stage (the minimum is reported, as the paper's "100-best").
    #[arg(long, default_value_t = 20)]
    pub runs: usize,
    /// Rendered image width (height follows at 4:3, as eq. 7).
    #[arg(long, default_value_t = DEMO_WIDTH)]
    pub width: usize,
    #[command(flatten)]
    pub matcher: MatcherArgs,
}

fn heading(title: &str) -> anyhow::Result<()> {
    outln!("\n== {title} ==");
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(args.runs >= 1, "--runs must be at least 1");
    outln!(
        "writing the scene, disparity and terrain map into {}",
        args.out.display()
    );
    anyhow::ensure!(
        (80..=1280).contains(&args.width) && args.width.is_multiple_of(4),
        "--width must be a multiple of 4 between 80 and 1280, got {}",
        args.width
    );
    let height = args.width * 3 / 4;

    heading("1. Hyperion as the paper configured it (eq. 1-18)")?;
    let hyperion = RobotLoader::from_preset("hyperion")?.build()?;
    out!("{}", format_report(&hyperion, &evaluate(&hyperion)));

    heading(&format!(
        "2. A rendered rock field, {}x{height}",
        args.width
    ))?;
    let started = Instant::now();
    let scene = parallax_scene::builtin_scene(args.width, height)?;
    let scene_dir = args.out.join("scene");
    parallax_scene::write_scene(&scene, &scene_dir)?;
    let rocks = scene.rocks.as_ref().map_or(0, |r| r.len());
    outln!(
        "rendered in {:.0} ms: {} rocks, written to {} (im0.png, im1.png, disp0GT.pfm, calib.txt, rocks.json)",
        started.elapsed().as_secs_f64() * 1e3,
        rocks,
        scene_dir.display()
    );

    heading("3. Stereo engine: rectify -> disparity -> point cloud")?;
    let calib = load_calibration(&[scene_dir.join(parallax_scene::CALIB_FILE)])?;
    let pair = load_pair(
        &scene_dir.join(parallax_scene::LEFT_FILE),
        &scene_dir.join(parallax_scene::RIGHT_FILE),
        Some(&calib),
        1,
    )?;
    let pose = GroundPose {
        camera_height_m: scene
            .calib
            .camera_height_m
            .context("the built-in scene has no camera height")?,
        tilt_deg: scene
            .calib
            .tilt_deg
            .context("the built-in scene has no tilt")?,
    };
    let mut engine = StereoEngine::new(EngineConfig {
        matcher: args.matcher.params_for_maps(Algorithm::Sgm),
        ground: Some(pose),
        ..Default::default()
    })?;
    let frame = engine.process(&pair)?;
    let disparity_path = args.out.join("disparity.pfm");
    parallax_image::write_pfm(&disparity_path, &frame.disparity)?;
    if let Some(truth) = &scene.disparity_gt {
        let errors = errors_against_truth(&frame.disparity, truth);
        let (bad1, bad2, density) = (
            errors.bad_pct(1.0),
            errors.bad_pct(2.0),
            errors.density_pct(),
        );
        outln!(
            "disparity written to {}: density {density:.1} %, bad-1.0 {bad1:.1} %, bad-2.0 {bad2:.1} % of ground-truth pixels (a missing estimate counts as bad)",
            disparity_path.display()
        );
    }
    let cloud = frame
        .cloud
        .as_ref()
        .context("the engine produced no point cloud")?;
    let points: Vec<[f32; 3]> = cloud
        .points
        .iter()
        .copied()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    outln!(
        "{} valid 3-D points in the ground frame (camera {:.2} m high, tilted {:.0} deg down)",
        points.len(),
        pose.camera_height_m,
        pose.tilt_deg
    );

    heading("4. Stereo Mapper: 2.5-D terrain map with goodness")?;
    let params = TerrainParams::default();
    let mut mapper = TerrainMapper::new(params.clone())?;
    let patch_cells = mapper.patch_radius_cells();
    let map = mapper.map(&points);
    let counts = map.class_counts();
    let files = write_map_files(
        &args.out.join("terrain"),
        map,
        &params,
        patch_cells,
        &RenderOptions::default(),
    )?;
    outln!(
        "{} cells of {:.3} m: {} safe, {} somewhat safe, {} unsafe, {} unknown; drawn to {}",
        map.geometry().len(),
        params.cell_m,
        counts.safe,
        counts.somewhat_safe,
        counts.r#unsafe,
        counts.unknown,
        files.png.display()
    );

    heading(&format!(
        "5. Stage timings on this machine, best of {} (paper Table 2 layout)",
        args.runs
    ))?;
    // the same work as `parallax bench stereo`: the pair as a raw pinhole pair, so the
    // rectify stage remaps it (the rendered pair itself is already rectified and would
    // only be copied)
    let mut raw =
        StereoCalibration::from_geometry(&scene.calib.rectified_geometry(), "built-in scene");
    raw.rectified = false;
    let input = BenchInput {
        description: scene.name.clone(),
        pair: StereoPair {
            calibration: Some(raw),
            ..pair
        },
        pose,
    };
    let size = input.native_size();
    let report = benchmark(
        &input,
        &[(size, 1)],
        &args.matcher.params(Algorithm::Sgm),
        args.runs,
        |_| {},
    )?;
    out!("{}", table2::render(&[&report]));
    let measured = measured_hyperion(&report, size)?;
    outln!(
        "(paper, 700 MHz Pentium III at 320x240: pre 5.0, disparity 45.9, point cloud 27.1, total 78.0 ms; \
         here the pair is remapped as a raw pinhole pair, the work `parallax bench stereo` times)"
    );
    outln!(
        "measured terrain factor (stereo + terrain) / stereo = {:.2} (the paper assumed 3, eq. 18)",
        measured.terrain_factor
    );

    heading("6. Hyperion's design with this machine's measured coefficients")?;
    let machine = &report.machine;
    outln!(
        "{} at {:.0} MHz ({}): alpha = {:.2} ms/ns, beta = 0 (one clock speed), terrain factor {:.2}",
        if machine.cpu_model.is_empty() { "this CPU" } else { machine.cpu_model.as_str() },
        measured.clock_mhz,
        machine.clock_source,
        measured.alpha_ms_per_ns,
        measured.terrain_factor
    );
    outln!(
        "T_stereo {:.1} ms -> T_response {:.1} ms -> D_response {:.2} cm at {} m/s (paper: 106.2 ms, 3.2 cm)",
        measured.report.t_stereo_ms,
        measured.report.t_response_ms,
        measured.report.d_response_m * 100.0,
        measured.robot.robot.velocity_m_s
    );
    outln!(
        "\nNext: `parallax design --help`, `parallax disparity --help`, `parallax terrain --help`, `parallax bench stereo`."
    );
    Ok(())
}
