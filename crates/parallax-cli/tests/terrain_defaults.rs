//! The measurement behind the terrain map's robust defaults (README, *Robust defaults*):
//! on rendered rock fields, for candidate settings of the step statistic and the
//! uncertainty margin, recall of rocks ≥ 0.2 m within 6 m and false alarms on clear
//! known ground, scored by `parallax_lab::fidelity`. Not part of the suite (ignored):
//!
//! ```sh
//! PARALLAX_SWEEP_SCENES="scenes/s11_n1.5 scenes/s11_n6 ..." \
//!   cargo test --release -p parallax-cli --test terrain_defaults -- --ignored --nocapture
//! ```
//!
//! Each scene is matched once (SGM, the default matcher); every candidate then maps and
//! scores the same points. Prints one line per scene and candidate (and each missed rock),
//! then per noise level (the directory name's `_nSIGMA` suffix) the pooled recall and the
//! worst scene. `PARALLAX_SWEEP_GRID="means,K,SIGMA_D,MAX_STEP,UNDECIDED extremes,…"` sets
//! the candidates (step statistic, k, σ_d px, critical step m, undecided fraction);
//! `PARALLAX_SWEEP_CALIBRATE=1` also prints how the cells' σ compares with their real error.
//! The scenes of the README: `parallax render --seed S --tilt-deg 15 --noise-sigma N --out
//! scenes/sS_nN` (choosing seeds 11-18, validation seeds 21-25 and 41-45).

use parallax_lab::fidelity::{
    camera_points, disparity_noise, ground_points, ground_pose, height_noise, height_points,
    map_of, match_pair, measured_map, score_map, ScoreParams,
};
use parallax_matcher::MatcherParams;
use parallax_scene::load_scene;
use parallax_terrain::{Layer, StepFrom, TerrainParams};

/// Rocks at least this high, within this range, are the ones that must be found.
const OBSTACLE_HEIGHT_M: f64 = 0.2;
const RECALL_RANGE_M: f64 = 6.0;
const CELL_M: f64 = 0.125;

struct Candidate {
    name: String,
    params: TerrainParams,
    sigma_px: f64,
}

fn candidates() -> Vec<Candidate> {
    let mut out = Vec::new();
    let base = TerrainParams::default();
    let grid: Vec<(&str, StepFrom, f32, f64, f32, f32)> = std::env::var("PARALLAX_SWEEP_GRID")
        .ok()
        .map(|g| {
            g.split_whitespace()
                .filter_map(|c| {
                    let f: Vec<&str> = c.split(',').collect();
                    let step = if f.first()? == &"extremes" {
                        ("extremes", StepFrom::PointExtremes)
                    } else {
                        ("means", StepFrom::CellMeans)
                    };
                    Some((
                        step.0,
                        step.1,
                        f.get(1)?.parse().ok()?,
                        f.get(2)?.parse().ok()?,
                        f.get(3)?.parse().ok()?,
                        f.get(4)?.parse().ok()?,
                    ))
                })
                .collect()
        })
        .unwrap_or_else(|| {
            vec![
                ("extremes", StepFrom::PointExtremes, 0.0, 0.0, 0.2, 0.5),
                ("extremes", StepFrom::PointExtremes, 2.0, 0.21, 0.2, 0.5),
                ("means", StepFrom::CellMeans, 0.0, 0.0, 0.2, 0.5),
                ("means", StepFrom::CellMeans, 1.0, 0.21, 0.2, 0.5),
                ("means", StepFrom::CellMeans, 2.0, 0.21, 0.2, 0.5),
                ("means", StepFrom::CellMeans, 3.0, 0.21, 0.2, 0.5),
                ("means", StepFrom::CellMeans, 2.0, 0.21, 0.18, 0.5),
                ("means", StepFrom::CellMeans, 3.0, 0.21, 0.18, 0.5),
            ]
        });
    for (step_name, step_from, k, sigma_px, max_step_m, undecided) in grid {
        out.push(Candidate {
            name: format!("{step_name} k{k} sd{sigma_px} step{max_step_m} u{undecided}"),
            params: TerrainParams {
                step_from,
                uncertainty_sigmas: k,
                max_step_m,
                undecided_fraction: undecided,
                ..base.clone()
            },
            sigma_px,
        });
    }
    out
}

/// The matcher of the sweep: SGM's defaults, with `PARALLAX_SWEEP_MATCHER="key=value …"`
/// overrides (uniqueness, p1, p2, speckle, speckle_range, lr) to study the matcher's part.
fn sweep_matcher() -> MatcherParams {
    let mut m = MatcherParams::sgm();
    for kv in std::env::var("PARALLAX_SWEEP_MATCHER")
        .unwrap_or_default()
        .split_whitespace()
    {
        let Some((k, v)) = kv.split_once('=') else {
            continue;
        };
        let Ok(x) = v.parse::<f64>() else { continue };
        match k {
            "uniqueness" => m.uniqueness_ratio = x as u32,
            "p1" => m.sgm.p1 = x as _,
            "p2" => m.sgm.p2 = x as _,
            "speckle" => m.speckle_size = x as usize,
            "speckle_range" => m.speckle_range_px = x as f32,
            "lr" => m.lr_max_diff = x as i32,
            _ => eprintln!("PARALLAX_SWEEP_MATCHER: unknown key {k}"),
        }
    }
    m
}

#[derive(Default, Clone)]
struct Tally {
    worst_recall: f64,
    worst_fa: f64,
    rocks: usize,
    found: usize,
    scenes: usize,
}

#[test]
#[ignore = "a measurement (minutes), not a test: see the module docs"]
fn sweep_terrain_defaults() -> anyhow::Result<()> {
    let Ok(list) = std::env::var("PARALLAX_SWEEP_SCENES") else {
        eprintln!("SKIP: set PARALLAX_SWEEP_SCENES to scene directories");
        return Ok(());
    };
    let cands = candidates();
    let score = ScoreParams {
        band_m: 0.5,
        known_fraction: 0.5,
        obstacle_height_m: OBSTACLE_HEIGHT_M,
    };
    let mut tallies: Vec<(String, Vec<Tally>)> = Vec::new();
    for dir in list.split_whitespace() {
        let scene = load_scene(dir)?;
        let noise_level = dir.rsplit("_n").next().unwrap_or("?").to_string();
        let pose = ground_pose(&scene)?;
        let gt = scene
            .disparity_gt
            .clone()
            .ok_or_else(|| anyhow::anyhow!("no GT"))?;
        let m = match_pair(
            &scene.left,
            &scene.right,
            Some(&gt),
            &scene.calib,
            &sweep_matcher(),
        )?;
        let (sigma_d, _) = disparity_noise(&m.disparity, &gt);
        let points = ground_points(&camera_points(&m.disparity, &scene.calib)?, &pose);
        let gt_ground = ground_points(&camera_points(&gt, &scene.calib)?, &pose);
        let truth_pts = scene
            .height_gt
            .as_ref()
            .map(height_points)
            .ok_or_else(|| anyhow::anyhow!("no heightGT"))?;
        let base = TerrainParams::default();
        let truth = map_of(&base, CELL_M, &truth_pts, None)?;
        let seen = map_of(&base, CELL_M, &gt_ground, Some(1))?;
        let visible: Vec<bool> = seen.layer(Layer::Count).iter().map(|&n| n >= 1.0).collect();
        println!("{dir}: sigma_d {sigma_d:?} px (robust, SGM vs disp0GT)");
        if std::env::var("PARALLAX_SWEEP_CALIBRATE").is_ok() {
            calibrate(&scene, &pose, &points, &truth)?;
        }
        let slot = match tallies.iter().position(|(n, _)| *n == noise_level) {
            Some(i) => i,
            None => {
                tallies.push((
                    noise_level.clone(),
                    vec![
                        Tally {
                            worst_recall: 1.0,
                            ..Tally::default()
                        };
                        cands.len()
                    ],
                ));
                tallies.len() - 1
            }
        };
        for (ci, c) in cands.iter().enumerate() {
            let noise = height_noise(&scene.calib, &pose, c.sigma_px)?;
            let map = measured_map(&c.params, CELL_M, &points, noise.as_ref())?;
            let s = score_map(&map, &truth, &visible, scene.rocks.as_deref(), &score);
            let near: Vec<_> = s
                .rocks_seen
                .iter()
                .filter(|r| r.y_m <= RECALL_RANGE_M && r.height_m >= OBSTACLE_HEIGHT_M)
                .collect();
            let found = near.iter().filter(|r| r.detected).count();
            let recall = if near.is_empty() {
                1.0
            } else {
                found as f64 / near.len() as f64
            };
            let fa = s.false_alarm_rate.unwrap_or(0.0);
            println!(
                "  {:<40} recall6 {found}/{} FA {:.4} known {} range {:.1}",
                c.name,
                near.len(),
                fa,
                s.known_cells,
                s.known_range_m
            );
            for r in near.iter().filter(|r| !r.detected) {
                println!(
                    "    missed rock {} at y {:.2} m, {:.3} m high (known {})",
                    r.id, r.y_m, r.height_m, r.known
                );
            }
            let t = &mut tallies[slot].1[ci];
            t.worst_recall = t.worst_recall.min(recall);
            t.worst_fa = t.worst_fa.max(fa);
            t.rocks += near.len();
            t.found += found;
            t.scenes += 1;
        }
    }
    println!("\nper noise level: candidate, rocks found/eligible (pooled), worst scene recall, worst scene FA");
    for (level, ts) in &tallies {
        for (c, t) in cands.iter().zip(ts) {
            println!(
                "sigma {level:>4} {:<40} {:>3}/{:<3} worst recall {:.2} worst FA {:.4} ({} scenes)",
                c.name, t.found, t.rocks, t.worst_recall, t.worst_fa, t.scenes
            );
        }
    }
    Ok(())
}

/// How well the cells' σ describes their real error: on cells the truth calls safe, the
/// RMS of (measured − true mean height) against the RMS of the mapper's σ, and the
/// fraction beyond 2σ.
fn calibrate(
    scene: &parallax_scene::Scene,
    pose: &parallax_geometry::GroundFromCamera,
    points: &[[f32; 3]],
    truth: &parallax_terrain::TerrainMap,
) -> anyhow::Result<()> {
    use parallax_terrain::{CellClass, HeightVariance, TerrainMapper};
    let noise = height_noise(
        &scene.calib,
        pose,
        parallax_terrain::DEFAULT_DISPARITY_SIGMA_PX,
    )?
    .ok_or_else(|| anyhow::anyhow!("no noise model"))?;
    let mut mapper = TerrainMapper::new(TerrainParams::default())?;
    let map = mapper
        .map_with_variance(points, HeightVariance::Stereo(&noise))?
        .clone();
    let sigma = mapper.height_sigma_m().unwrap_or(&[]).to_vec();
    let (mut e2, mut s2, mut n, mut beyond) = (0.0f64, 0.0f64, 0usize, 0usize);
    let g = map.geometry();
    for row in 0..g.rows {
        for col in 0..g.cols {
            let i = row * g.cols + col;
            let (_, y) = g.cell_centre(col, row);
            if truth.class(col, row) != CellClass::Safe || !(1.0..=8.0).contains(&y) {
                continue;
            }
            let (m, t) = (
                map.value(Layer::MeanHeight, col, row),
                truth.value(Layer::MeanHeight, col, row),
            );
            if !(m.is_finite() && t.is_finite() && map.value(Layer::Count, col, row) >= 3.0) {
                continue;
            }
            let e = f64::from(m - t);
            let s = f64::from(sigma[i]);
            e2 += e * e;
            s2 += s * s;
            n += 1;
            beyond += usize::from(e.abs() > 2.0 * s);
        }
    }
    let n = n.max(1) as f64;
    println!(
        "  calibration: noise scale {:.2}, RMS error {:.4} m, RMS sigma {:.4} m (ratio {:.2}), beyond 2 sigma {:.3}",
        mapper.noise_scale(),
        (e2 / n).sqrt(),
        (s2 / n).sqrt(),
        (e2 / s2.max(1e-12)).sqrt(),
        beyond as f64 / n
    );
    Ok(())
}
