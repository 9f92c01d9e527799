//! `parallax fidelity`: the terrain-fidelity study (paper Section 7.2) on scene
//! directories with ground truth; the work is `parallax_lab::fidelity`, this command
//! parses flags and prints.

use crate::args::matcher::AlgorithmArg;
use parallax_matcher::MatcherParams;
use std::path::PathBuf;

use anyhow::Context;
use parallax_bench::SizeSpec;
use parallax_lab::fidelity::{
    figures, fit::fit_acuity, study_scene, summarize, DisparitySource, FidelityConfig,
    FidelityResult,
};
use parallax_scene::load_scene;
use parallax_terrain::TerrainParams;

/// Score terrain maps against ground truth across image sizes and cell sizes.
///
/// For every scene × size (decimation, as the paper) × cell: block matcher → point cloud in
/// the ground frame → terrain map, scored against the truth (the map of heightGT.pfm when the
/// scene has it, else the map of the full-resolution GT disparity). Known range: far edge of
/// the unbroken run of 0.5 m bands (ground y) from the nearest visible one in which ≥ 50 % of
/// the visible cells are known. Recall: rocks ≥ h_obs within the known range covered by an
/// unsafe cell (for scenes without rocks.json: reference-unsafe cells). False alarms: known
/// cells within the known range that the truth calls safe and the map unsafe. The measured
/// detection range (y of the nearest missed rock ≥ h_obs) is compared with eq. 12 and the
/// fitted acuity model.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene directories (Middlebury 2014 / ETH3D layout: im0.png, im1.png, calib.txt,
    /// disp0GT.pfm; optional rocks.json, heightGT.pfm + heightGT.json).
    #[arg(long, num_args = 1.., required = true)]
    pub scenes: Vec<PathBuf>,
    /// Image sizes: WIDTHxHEIGHT (a power-of-two decimation of each scene) or /FACTOR.
    #[arg(long, value_delimiter = ',', default_value = "320x240,160x120,80x60")]
    pub sizes: Vec<String>,
    /// Terrain-map cell sizes, metres.
    #[arg(long, value_delimiter = ',', default_value = "0.125,0.25")]
    pub cells_m: Vec<f64>,
    /// Write the results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the figures (maps per scene, recall vs range per cell) into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Disparity of the measured maps: the matcher, or the (decimated) GT disparity (scorer check).
    #[arg(long, value_parser = ["matcher", "gt"], default_value = "matcher")]
    pub source: String,
    /// Matcher correlation window (odd; block matching).
    #[arg(long, default_value_t = 9)]
    pub window: usize,
    /// Disparity algorithm of the measured maps (sgm: semi-global with its defaults).
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Sgm)]
    pub algorithm: AlgorithmArg,
    /// Map depth forward and width across, metres.
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_DEPTH_M)]
    pub depth_m: f32,
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_WIDTH_M)]
    pub width_m: f32,
    /// Minimum points for a cell to be known (the mapper's n_min).
    #[arg(long, default_value_t = parallax_terrain::DEFAULT_MIN_POINTS)]
    pub min_points: u32,
    /// Fit the acuity model (ρ, σ, k) to these results and print it.
    #[arg(long)]
    pub fit: bool,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

fn print_table(results: &[FidelityResult]) -> anyhow::Result<()> {
    outln!(
        "{:<22} {:>8} {:>6} {:>8} {:>7} {:>6} {:>8} {:>9} {:>9} {:>9} {:>7} {:>6}",
        "scene",
        "size",
        "cell",
        "known_m",
        "recall",
        "rocks",
        "FA",
        "det_m",
        "eq12_m",
        "acuity_m",
        "sigma",
        "dens"
    );
    for r in results {
        let s = &r.score;
        let det = s.measured_detection_range_m.map(|d| {
            format!(
                "{}{d:.2}",
                if s.detection_range_is_lower_bound {
                    ">"
                } else {
                    ""
                }
            )
        });
        outln!(
            "{:<22} {:>8} {:>6.3} {:>8.2} {:>7} {:>6} {:>8} {:>9} {:>9.2} {:>9.2} {:>7} {:>6}",
            r.scene,
            r.size,
            r.cell_m,
            s.known_range_m,
            opt(s.recall, 2),
            if s.eligible_rocks > 0 {
                format!("{}/{}", s.detected_rocks, s.eligible_rocks)
            } else {
                format!("c{}", s.eligible_cells)
            },
            opt(s.false_alarm_rate, 4),
            det.unwrap_or_else(|| "-".into()),
            r.predicted_detection_range_m,
            r.acuity_detection_range_m,
            opt(r.disparity_noise_px, 3),
            opt(r.density, 2),
        );
    }
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    let sizes = args
        .sizes
        .iter()
        .map(|s| SizeSpec::parse(s).context("--sizes"))
        .collect::<anyhow::Result<Vec<_>>>()?;
    anyhow::ensure!(
        !args.cells_m.is_empty(),
        "--cells-m needs at least one cell size"
    );
    let mut cfg = FidelityConfig {
        sizes,
        cells_m: args.cells_m.clone(),
        source: if args.source == "gt" {
            DisparitySource::GroundTruth
        } else {
            DisparitySource::Matcher
        },
        terrain: TerrainParams {
            depth_m: args.depth_m,
            width_m: args.width_m,
            min_points: args.min_points,
            ..TerrainParams::default()
        },
        ..FidelityConfig::default()
    };
    if args.algorithm == AlgorithmArg::Sgm {
        cfg.matcher = MatcherParams::sgm_for_maps();
    }
    cfg.matcher.correlation_window_size = args.window;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut results = Vec::new();
    let mut notes = Vec::new();
    for dir in &args.scenes {
        let scene = load_scene(dir).with_context(|| format!("loading scene {}", dir.display()))?;
        for note in scene.unavailable_scores() {
            eprintln!("note: {note}");
            notes.push(note);
        }
        let study =
            study_scene(&scene, &cfg).with_context(|| format!("studying {}", dir.display()))?;
        if let Some(out) = &args.out {
            let path = out.join(format!("{}_maps.png", scene.name));
            figures::write_scene_maps(&study.maps, &path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        results.extend(study.results);
    }
    print_table(&results)?;
    if let Some(out) = &args.out {
        for &cell in &args.cells_m {
            let path = out.join(format!("recall_vs_range_{:.0}mm.png", cell * 1000.0));
            figures::write_recall_plot(&results, cell, &cfg.source_label(), &path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let fit = args.fit.then(|| {
        fit_acuity(
            &results,
            f64::from(args.depth_m),
            f64::from(args.min_points),
        )
    });
    if let Some(f) = &fit {
        outln!(
            "acuity fit: rho = {:.4} ({} known ranges, RMS {:.2} m); k = {:.2} (min {:.2}; {} of {} known rocks misclassified, eq. 12 form: {}), sigma = {:.3} px pooled {:?}; detection RMS eq.12 {:.2} m vs acuity {:.2} m ({} ranges)",
            f.point_density,
            f.known_range_samples,
            f.known_range_rms_m,
            f.sigma_multiplier,
            f.sigma_multiplier_min,
            f.rock_misclassified,
            f.rock_samples,
            f.eq12_rock_misclassified,
            f.disparity_noise_px,
            f.disparity_noise_px_by_columns,
            f.eq12_detection_rms_m,
            f.acuity_detection_rms_m,
            f.detection_samples
        );
    }
    if let Some(path) = &args.json {
        let doc = serde_json::json!({
            "results": results,
            "summary": summarize(&results),
            "acuity_fit": fit,
            "notes": notes,
            "source": args.source,
            "min_points": args.min_points,
        });
        crate::out::write_file(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    Ok(())
}
