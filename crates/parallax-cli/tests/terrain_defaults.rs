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
//! worst scene. `PARALLAX_SWEEP_GRID="means,K,SIGMA_D,MAX_STEP,UNDECIDED[,ERROR] extremes,…"`
//! sets the candidates (step statistic `means`, `extremes` or `median`, k, σ_d px, critical
//! step m, undecided fraction, and optionally `ray` or `vertical`: with or without the slope
//! range error, default the library's) and optionally k_pos, the position margin
//! (`TerrainParams::position_sigmas`, default the library's) and `scatter` (with the
//! cell's own scatter, `TerrainParams::cell_scatter`) and a 9th the sparse-cell fraction
//! (`TerrainParams::min_count_fraction`) and a 10th `planemeans` the plane over cell means
//! (`TerrainParams::plane_from`, `PlaneFrom::CellMeans`; `planepoints` the points), an 11th the edge smear in image rows
//! (`TerrainParams::edge_smear_px`) and a 12th `scaled` that smear times the frame's
//! noise scale (`TerrainParams::edge_smear_scaled`; `rows` without), a 13th the spread
//! cap of the plane fit (`TerrainParams::spread_cap`, 0 off);
//! `PARALLAX_SWEEP_CALIBRATE=1` also prints how the
//! first candidate's cell σ compares with their real error; `PARALLAX_SWEEP_FA_DETAIL=1`
//! where the false alarms lie (distance to the truth's hazards, range, which statistic);
//! `PARALLAX_SWEEP_DUMP=s23_n6` every false alarm of the scenes whose path contains it;
//! `PARALLAX_SWEEP_MIN_POINTS=N` sets every candidate's `min_points`;
//! `PARALLAX_SWEEP_SUPPORT_PX=W` gives the noise model the matcher's support window (px)
//! for the position margin (`StereoHeightNoise::with_support_window`);
//! `PARALLAX_SWEEP_EDGE=S,TAU` drops every pixel whose disparity falls by more than TAU px
//! over ±S rows beyond level ground's b·cos θ/H px a row (a silhouette ramp) before
//! mapping; `PARALLAX_SWEEP_ROCKS=1` prints each eligible rock's highest cell and the
//! lowest cell of its patch (mean, highest point, count, σ, truth) and, for both, where
//! their pixels truly are (the same pixels through `disp0GT`), as `PARALLAX_SWEEP_DUMP`
//! does for each false alarm's highest cell.
//! The scenes of the README: `parallax render --seed S --tilt-deg 15 --noise-sigma N --out
//! scenes/sS_nN` (choosing seeds 11-18, validation seeds 21-25 and 41-45; round 5's fresh
//! sets 101-105 and 111-115; round 6 chose on all of those and evaluated on 121-125 and
//! 131-135; round 7 chose on those six and evaluated on 141-145 and 151-155; round 8 chose
//! on those eight and evaluated on 161-165 and 171-175).
//! A candidate's fields left out take `TerrainParams::default()`'s values, which since
//! round 8 are its pick: the first round's defaults are
//! `means,2,0.21,0.2,0.75,vertical,0,plain,0,planepoints,0,rows,0`, round 7's
//! `means,1.25,0.21,0.2,0.4,vertical,1,scatter,0.25,planepoints,3,scaled,0`, round 8's
//! (the defaults) the same with a 13th field `1.5`.
//! `PARALLAX_SWEEP_PATCH=1` with `PARALLAX_SWEEP_DUMP` also prints each false alarm's
//! 5 × 5 patch (per cell: mean / spread / count / true mean).

use parallax_lab::fidelity::{
    camera_points, disparity_noise, ground_points, ground_pose, height_noise, height_points,
    map_of, match_pair, measured_map, score_map, ScoreParams,
};
use parallax_matcher::MatcherParams;
use parallax_scene::load_scene;
use parallax_terrain::{Layer, PlaneFrom, StepFrom, TerrainParams};

/// Rocks at least this high, within this range, are the ones that must be found.
const OBSTACLE_HEIGHT_M: f64 = 0.2;
const RECALL_RANGE_M: f64 = 6.0;
const CELL_M: f64 = 0.125;

struct Candidate {
    name: String,
    params: TerrainParams,
    sigma_px: f64,
}

/// The grid without `PARALLAX_SWEEP_GRID`: round 1's step statistics and margins.
const DEFAULT_GRID: &str = "extremes,0,0,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    extremes,2,0.21,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,0,0,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,1,0.21,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,2,0.21,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,3,0.21,0.2,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,2,0.21,0.18,0.5,vertical,0,plain,0,planepoints,0,rows,0 \
    means,3,0.21,0.18,0.5,vertical,0,plain,0,planepoints,0,rows,0";

fn candidates() -> Vec<Candidate> {
    let base = TerrainParams {
        min_points: std::env::var("PARALLAX_SWEEP_MIN_POINTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(TerrainParams::default().min_points),
        ..TerrainParams::default()
    };
    let grid = std::env::var("PARALLAX_SWEEP_GRID").unwrap_or_else(|_| DEFAULT_GRID.into());
    grid.split_whitespace()
        .filter_map(|spec| candidate(spec, &base))
        .collect()
}

/// One candidate of the grid (the fields of the module docs; a field left out takes
/// `base`'s value), or `None` when a required field does not parse.
fn candidate(spec: &str, base: &TerrainParams) -> Option<Candidate> {
    let f: Vec<&str> = spec.split(',').collect();
    let (step_name, step_from) = match *f.first()? {
        "extremes" => ("extremes", StepFrom::PointExtremes),
        "median" => ("median", StepFrom::MedianReference),
        _ => ("means", StepFrom::CellMeans),
    };
    let k: f32 = f.get(1)?.parse().ok()?;
    let sigma_px: f64 = f.get(2)?.parse().ok()?;
    let max_step_m: f32 = f.get(3)?.parse().ok()?;
    let undecided: f32 = f.get(4)?.parse().ok()?;
    let ray = match f.get(5).copied() {
        Some("vertical") => false,
        Some("ray") => true,
        _ => base.slope_range_error,
    };
    let number = |i: usize, default: f32| f.get(i).and_then(|v| v.parse().ok()).unwrap_or(default);
    let k_pos = number(6, base.position_sigmas);
    let scatter = f.get(7).map_or(base.cell_scatter, |v| *v == "scatter");
    let sparse = number(8, base.min_count_fraction);
    let plane_from = match f.get(9).copied() {
        Some("planemeans") => PlaneFrom::CellMeans,
        Some("planepoints") => PlaneFrom::Points,
        _ => base.plane_from,
    };
    let smear = number(10, base.edge_smear_px);
    let scaled = match f.get(11).copied() {
        Some("scaled") => true,
        Some("rows") => false,
        _ => base.edge_smear_scaled,
    };
    let spread_cap = number(12, base.spread_cap);
    let error = if ray { "ray" } else { "vertical" };
    let scatter_name = if scatter { " scatter" } else { "" };
    let plane_name = if plane_from == PlaneFrom::CellMeans {
        " planemeans"
    } else {
        ""
    };
    let smear_name = if smear > 0.0 {
        format!(" e{smear}{}", if scaled { "s" } else { "" })
    } else {
        String::new()
    };
    let cap_name = if spread_cap > 0.0 {
        format!(" c{spread_cap}")
    } else {
        String::new()
    };
    let sparse_name = if sparse > 0.0 {
        format!(" f{sparse}")
    } else {
        String::new()
    };
    Some(Candidate {
        name: format!(
            "{step_name} k{k} sd{sigma_px} step{max_step_m} u{undecided} {error} p{k_pos}{scatter_name}{sparse_name}{plane_name}{smear_name}{cap_name}"
        ),
        params: TerrainParams {
            step_from,
            uncertainty_sigmas: k,
            max_step_m,
            undecided_fraction: undecided,
            slope_range_error: ray,
            position_sigmas: k_pos,
            cell_scatter: scatter,
            min_count_fraction: sparse,
            plane_from,
            edge_smear_px: smear,
            edge_smear_scaled: scaled,
            spread_cap,
            ..base.clone()
        },
        sigma_px,
    })
}

/// The matcher of the sweep: SGM's mapping defaults (`MatcherParams::sgm_for_maps`), with `PARALLAX_SWEEP_MATCHER="key=value …"`
/// overrides (uniqueness, p1, p2, p2_gamma, overlap, speckle, speckle_range, lr) to study the
/// matcher's part (`uniqueness=10 p1=12 p2=100 p2_gamma=0 overlap=48`: SGM's first defaults).
fn sweep_matcher() -> MatcherParams {
    let mut m = MatcherParams::sgm_for_maps();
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
            "p2_gamma" => m.sgm.p2_gamma = x as _,
            "overlap" => m.sgm.band_overlap_rows = x as usize,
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
        let mut disparity = m.disparity.clone();
        if let Some((s, tau)) = std::env::var("PARALLAX_SWEEP_EDGE").ok().and_then(|v| {
            let (a, b) = v.split_once(',')?;
            Some((a.parse::<usize>().ok()?, b.parse::<f32>().ok()?))
        }) {
            let (h, t) = (
                scene.calib.camera_height_m.unwrap_or(1.44),
                scene.calib.tilt_deg.unwrap_or(15.0),
            );
            let g = (scene.calib.baseline_m * t.to_radians().cos() / h) as f32;
            let (w, hh) = (disparity.width(), disparity.height());
            let src = m.disparity.data().to_vec();
            let mut cut = 0usize;
            for v in s..hh.saturating_sub(s) {
                for u in 0..w {
                    let (a, b) = (src[(v + s) * w + u], src[(v - s) * w + u]);
                    if a.is_finite() && b.is_finite() && a - b - 2.0 * s as f32 * g > tau {
                        disparity.data_mut()[v * w + u] = f32::NAN;
                        cut += 1;
                    }
                }
            }
            println!("  edge mask s {s} tau {tau}: {cut} pixels cut");
        }
        let cam_m = camera_points(&disparity, &scene.calib)?;
        let cam_gt = camera_points(&gt, &scene.calib)?;
        let points = ground_points(&cam_m, &pose);
        let gt_ground = ground_points(&cam_gt, &pose);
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
            calibrate(&scene, &pose, &points, &truth, &cands[0].params)?;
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
            let support: f64 = std::env::var("PARALLAX_SWEEP_SUPPORT_PX")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0);
            let noise = height_noise(&scene.calib, &pose, c.sigma_px)?
                .map(|n| n.with_support_window(support));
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
            if std::env::var("PARALLAX_SWEEP_DUMP").is_ok_and(|d| dir.contains(&d)) {
                dump_fa(
                    &scene,
                    &pose,
                    &points,
                    &truth,
                    &c.params,
                    c.sigma_px,
                    s.known_range_m,
                    (&cam_m, &cam_gt),
                )?;
            }
            if std::env::var("PARALLAX_SWEEP_FA_DETAIL").is_ok() {
                fa_detail(&map, &truth, s.known_range_m);
            }
            if std::env::var("PARALLAX_SWEEP_ROCKS").is_ok() {
                rock_detail(
                    &scene,
                    &pose,
                    &points,
                    &truth,
                    &visible,
                    &c.params,
                    c.sigma_px,
                    (&cam_m, &cam_gt),
                )?;
            }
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

/// Where the false alarms lie: by distance (cells, Chebyshev) to the nearest cell the
/// truth calls unsafe, and by range (1 m bins).
fn fa_detail(map: &parallax_terrain::TerrainMap, truth: &parallax_terrain::TerrainMap, range: f64) {
    use parallax_terrain::CellClass;
    let g = map.geometry();
    let (mut by_dist, mut by_y) = ([0usize; 5], [0usize; 10]);
    // The nearest truth-unsafe cell lies nearer the robot (the alarm is behind it), level,
    // or farther.
    let mut side = [0usize; 3];
    // Which raw statistic is largest against its critical value: step, slope, roughness.
    let mut worst = [0usize; 3];
    let p = TerrainParams::default();
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (_, y) = g.cell_centre(col, row);
            if f64::from(y) > range
                || truth.class(col, row) != CellClass::Safe
                || map.class(col, row) != CellClass::Unsafe
            {
                continue;
            }
            let (mut d, mut at) = (4, 1);
            for rr in row.saturating_sub(3)..=(row + 3).min(g.rows - 1) {
                for cc in col.saturating_sub(3)..=(col + 3).min(g.cols - 1) {
                    let dd = rr.abs_diff(row).max(cc.abs_diff(col));
                    if truth.class(cc, rr) == CellClass::Unsafe && dd < d {
                        d = dd;
                        at = if rr > row {
                            0
                        } else if rr == row {
                            1
                        } else {
                            2
                        };
                    }
                }
            }
            side[at] += 1;
            let h = [
                map.value(Layer::Step, col, row) / p.max_step_m,
                map.value(Layer::Slope, col, row) / p.max_slope_deg,
                map.value(Layer::Roughness, col, row) / p.max_roughness_m,
            ];
            let w = (0..3)
                .max_by(|&a, &b| h[a].partial_cmp(&h[b]).unwrap_or(std::cmp::Ordering::Less))
                .unwrap_or(0);
            worst[w] += 1;
            by_dist[d] += 1;
            by_y[(y as usize).min(9)] += 1;
        }
    }
    println!("    FA cells by distance to truth-unsafe 0..3,4+ {by_dist:?}, by range 0..9 m {by_y:?}, hazard nearer/level/farther {side:?}, worst raw step/slope/roughness {worst:?}");
}

#[allow(clippy::too_many_arguments)]
/// Every false alarm of one map: the patch's highest and lowest cell means (offset, measured,
/// true, σ).
fn dump_fa(
    scene: &parallax_scene::Scene,
    pose: &parallax_geometry::GroundFromCamera,
    points: &[[f32; 3]],
    truth: &parallax_terrain::TerrainMap,
    params: &TerrainParams,
    sigma_px: f64,
    range: f64,
    (cam_m, cam_gt): (&[[f32; 3]], &[[f32; 3]]),
) -> anyhow::Result<()> {
    use parallax_terrain::{CellClass, HeightVariance, TerrainMapper};
    let noise =
        height_noise(&scene.calib, pose, sigma_px)?.ok_or_else(|| anyhow::anyhow!("no noise"))?;
    let mut mapper = TerrainMapper::new(TerrainParams {
        cell_m: CELL_M as f32,
        ..params.clone()
    })?;
    let map = mapper
        .map_with_variance(points, HeightVariance::Stereo(&noise))?
        .clone();
    let sigma = mapper.height_sigma_m().unwrap_or(&[]).to_vec();
    let g = map.geometry();
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (_, y) = g.cell_centre(col, row);
            if f64::from(y) > range
                || truth.class(col, row) != CellClass::Safe
                || map.class(col, row) != CellClass::Unsafe
            {
                continue;
            }
            let (mut hi, mut lo) = ((0i32, 0i32, f32::NEG_INFINITY), (0i32, 0i32, f32::INFINITY));
            for rr in row.saturating_sub(2)..=(row + 2).min(g.rows - 1) {
                for cc in col.saturating_sub(2)..=(col + 2).min(g.cols - 1) {
                    if map.value(Layer::Count, cc, rr) < 3.0 {
                        continue;
                    }
                    let m = map.value(Layer::MeanHeight, cc, rr);
                    let o = (cc as i32 - col as i32, rr as i32 - row as i32);
                    if m > hi.2 {
                        hi = (o.0, o.1, m);
                    }
                    if m < lo.2 {
                        lo = (o.0, o.1, m);
                    }
                }
            }
            let at = |o: (i32, i32, f32)| {
                let (cc, rr) = ((col as i32 + o.0) as usize, (row as i32 + o.1) as usize);
                format!(
                    "({:+},{:+}) m {:.3} t {:.3} s {:.3} n {}",
                    o.0,
                    o.1,
                    o.2,
                    truth.value(Layer::MeanHeight, cc, rr),
                    sigma[rr * g.cols + cc],
                    map.value(Layer::Count, cc, rr)
                )
            };
            println!(
                "    FA y {y:.2} x {:.2} step {:.3} slope {:.1} rough {:.3} tstep {:.3} | hi {} | lo {}",
                g.cell_centre(col, row).0,
                map.value(Layer::Step, col, row),
                map.value(Layer::Slope, col, row),
                map.value(Layer::Roughness, col, row),
                truth.value(Layer::Step, col, row),
                at(hi),
                at(lo)
            );
            if std::env::var("PARALLAX_SWEEP_PATCH").is_ok() {
                for rr in row.saturating_sub(2)..=(row + 2).min(g.rows - 1) {
                    let mut line = String::new();
                    for cc in col.saturating_sub(2)..=(col + 2).min(g.cols - 1) {
                        line += &format!(
                            " {:6.3}/{:5.3}/{:3}/{:6.3}",
                            map.value(Layer::MeanHeight, cc, rr),
                            map.value(Layer::Variance, cc, rr).sqrt(),
                            map.value(Layer::Count, cc, rr),
                            truth.value(Layer::MeanHeight, cc, rr)
                        );
                    }
                    println!("       {line}");
                }
            }
            let hi_cell = ((col as i32 + hi.0) as usize, (row as i32 + hi.1) as usize);
            println!(
                "      hi pixels {}",
                pixels_in(pose, g, cam_m, cam_gt, hi_cell)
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
    params: &TerrainParams,
) -> anyhow::Result<()> {
    use parallax_terrain::{CellClass, HeightVariance, TerrainMapper};
    let noise = height_noise(
        &scene.calib,
        pose,
        parallax_terrain::DEFAULT_DISPARITY_SIGMA_PX,
    )?
    .ok_or_else(|| anyhow::anyhow!("no noise model"))?;
    let mut mapper = TerrainMapper::new(TerrainParams {
        cell_m: CELL_M as f32,
        ..params.clone()
    })?;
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

/// Every eligible rock of one map (`PARALLAX_SWEEP_ROCKS=1`): the true height, the truth
/// map's highest cell mean on its footprint (what the cell mean loses to the flanks), the
/// measured highest cell (mean, highest point, count, σ, its true mean), the lowest cell
/// mean of the patch around it (the step's lower end) and the step the margins leave.
#[allow(clippy::too_many_arguments)]
fn rock_detail(
    scene: &parallax_scene::Scene,
    pose: &parallax_geometry::GroundFromCamera,
    points: &[[f32; 3]],
    truth: &parallax_terrain::TerrainMap,
    visible: &[bool],
    params: &TerrainParams,
    sigma_px: f64,
    (cam_m, cam_gt): (&[[f32; 3]], &[[f32; 3]]),
) -> anyhow::Result<()> {
    use parallax_terrain::{CellClass, HeightVariance, TerrainMapper};
    let noise =
        height_noise(&scene.calib, pose, sigma_px)?.ok_or_else(|| anyhow::anyhow!("no noise"))?;
    let mut mapper = TerrainMapper::new(TerrainParams {
        cell_m: CELL_M as f32,
        ..params.clone()
    })?;
    let map = mapper
        .map_with_variance(points, HeightVariance::Stereo(&noise))?
        .clone();
    let sigma = mapper.height_sigma_m().unwrap_or(&[]).to_vec();
    let g = map.geometry();
    let k = params.uncertainty_sigmas;
    let c = f64::from(g.cell_m);
    let (x0, y0) = (f64::from(g.x_min_m), f64::from(g.y_min_m));
    for r in scene.rocks.as_deref().unwrap_or(&[]) {
        if r.height_m < OBSTACLE_HEIGHT_M || r.y_m > RECALL_RANGE_M {
            continue;
        }
        let mut cells = Vec::new();
        let rad = r.radius_m;
        let i0 = ((r.x_m - rad - x0) / c).floor().max(0.0) as usize;
        let i1 = (((r.x_m + rad - x0) / c).floor().max(0.0) as usize).min(g.cols - 1);
        let j0 = ((r.y_m - rad - y0) / c).floor().max(0.0) as usize;
        let j1 = (((r.y_m + rad - y0) / c).floor().max(0.0) as usize).min(g.rows - 1);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (xa, ya) = (x0 + i as f64 * c, y0 + j as f64 * c);
                let (dx, dy) = (
                    r.x_m - r.x_m.clamp(xa, xa + c),
                    r.y_m - r.y_m.clamp(ya, ya + c),
                );
                if dx * dx + dy * dy <= rad * rad {
                    cells.push((i, g.rows - 1 - j));
                }
            }
        }
        if !cells.iter().any(|&(i, j)| visible[j * g.cols + i]) {
            continue;
        }
        let found = cells
            .iter()
            .any(|&(i, j)| map.class(i, j) == CellClass::Unsafe);
        let val = |l: Layer, (i, j): (usize, usize)| map.value(l, i, j);
        let best = |m: &parallax_terrain::TerrainMap| {
            cells
                .iter()
                .copied()
                .filter(|&(i, j)| m.value(Layer::MeanHeight, i, j).is_finite())
                .max_by(|&a, &b| {
                    m.value(Layer::MeanHeight, a.0, a.1).total_cmp(&m.value(
                        Layer::MeanHeight,
                        b.0,
                        b.1,
                    ))
                })
        };
        let t_top = best(truth).map_or(f32::NAN, |a| truth.value(Layer::MeanHeight, a.0, a.1));
        let Some(top) = cells
            .iter()
            .copied()
            .filter(|&(i, j)| map.value(Layer::Count, i, j) >= params.min_points as f32)
            .max_by(|&a, &b| val(Layer::MeanHeight, a).total_cmp(&val(Layer::MeanHeight, b)))
        else {
            println!(
                "    rock {} y {:.2} h {:.3}: no known cell",
                r.id, r.y_m, r.height_m
            );
            continue;
        };
        let mut lo = (top, f32::INFINITY);
        for rr in top.1.saturating_sub(2)..=(top.1 + 2).min(g.rows - 1) {
            for cc in top.0.saturating_sub(2)..=(top.0 + 2).min(g.cols - 1) {
                if map.value(Layer::Count, cc, rr) < params.min_points as f32 {
                    continue;
                }
                let m = map.value(Layer::MeanHeight, cc, rr);
                if m < lo.1 {
                    lo = ((cc, rr), m);
                }
            }
        }
        let si = |(i, j): (usize, usize)| sigma[j * g.cols + i];
        let (mt, mb) = (val(Layer::MeanHeight, top), lo.1);
        let ground_t = truth.value(Layer::MeanHeight, lo.0 .0, lo.0 .1);
        let good_min = cells
            .iter()
            .map(|&(i, j)| map.value(Layer::Goodness, i, j))
            .filter(|g| g.is_finite())
            .fold(f32::INFINITY, f32::min);
        println!(
            "    rock {} {} y {:.2} h {:.3} r {:.2} | truth top mean {:.3} | top m {:.3} (t {:.3}) max {:.3} n {} s {:.3} | low m {:.3} (t {:.3}) s {:.3} n {} | step {:.3} step_lo {:.3} | min good {:.2} classes {}",
            r.id,
            if found { "found" } else { "MISSED" },
            r.y_m,
            r.height_m,
            r.radius_m,
            t_top,
            mt,
            truth.value(Layer::MeanHeight, top.0, top.1),
            val(Layer::MaxHeight, top),
            val(Layer::Count, top),
            si(top),
            mb,
            ground_t,
            si(lo.0),
            val(Layer::Count, lo.0),
            mt - mb,
            (mt - k * si(top)) - (mb + k * si(lo.0)),
            good_min,
            cells
                .iter()
                .map(|&(i, j)| match map.class(i, j) {
                    CellClass::Unsafe => 'U',
                    CellClass::Unknown => '?',
                    CellClass::Safe => 's',
                    CellClass::SomewhatSafe => 'm',
                })
                .collect::<String>()
        );
        println!(
            "      top pixels {}",
            pixels_in(pose, g, cam_m, cam_gt, top)
        );
        println!(
            "      low pixels {}",
            pixels_in(pose, g, cam_m, cam_gt, lo.0)
        );
    }
    Ok(())
}

/// The pixels whose measured point lands in `cell` (col, row): deciles of the measured
/// heights, the mean true height of the same pixels, how far (m, along y) their true point
/// lies from the measured one, and the fraction whose true point is in the same cell.
fn pixels_in(
    pose: &parallax_geometry::GroundFromCamera,
    g: &parallax_terrain::GridGeometry,
    cam_m: &[[f32; 3]],
    cam_gt: &[[f32; 3]],
    cell: (usize, usize),
) -> String {
    let cell_of = |p: [f32; 3]| -> Option<(usize, usize)> {
        let fx = (p[0] - g.x_min_m) / g.cell_m;
        let fy = (g.y_max_m() - p[1]) / g.cell_m;
        (fx >= 0.0 && fy >= 0.0 && (fx as usize) < g.cols && (fy as usize) < g.rows)
            .then_some((fx as usize, fy as usize))
    };
    let mut zs = Vec::new();
    let (mut tz, mut dy, mut same, mut nt) = (0.0f64, 0.0f64, 0usize, 0usize);
    for (pm, pt) in cam_m.iter().zip(cam_gt) {
        if !pm.iter().all(|v| v.is_finite()) {
            continue;
        }
        let q = pose.apply_f32(*pm);
        if cell_of(q) != Some(cell) {
            continue;
        }
        zs.push(q[2]);
        if pt.iter().all(|v| v.is_finite()) {
            let t = pose.apply_f32(*pt);
            tz += f64::from(t[2]);
            dy += f64::from(t[1] - q[1]);
            nt += 1;
            same += usize::from(cell_of(t) == Some(cell));
        }
    }
    zs.sort_by(f32::total_cmp);
    let q = |f: f64| {
        zs.get(((zs.len() as f64 - 1.0) * f).round() as usize)
            .copied()
            .unwrap_or(f32::NAN)
    };
    let nt1 = nt.max(1) as f64;
    format!(
        "[q10 {:.3} q25 {:.3} q50 {:.3} q75 {:.3} q90 {:.3}] true z {:.3} true-dy {:+.3} same cell {:.2}",
        q(0.1),
        q(0.25),
        q(0.5),
        q(0.75),
        q(0.9),
        tz / nt1,
        dy / nt1,
        same as f64 / nt1
    )
}
