//! The measurement behind the fused map's Done-when (terrain README, *Fusion over
//! frames*): a rendered drive (`parallax render --frames 8 --step-m 0.5`) fused as
//! `parallax terrain --sequence` does, scored against frame_000's truth (the first
//! frame's ground frame): recall of rocks ≥ 0.2 m seen within 6 m of some frame, false
//! alarms on clear known ground, and the known area against the first frame's map alone.
//! Not part of the suite (ignored):
//!
//! ```sh
//! PARALLAX_DRIVES="drive31 drive32" \
//!   cargo test --release -p parallax-cli --test terrain_drive_score -- --ignored --nocapture
//! ```
//!
//! `PARALLAX_DRIVE_MARGINS="K,UNDECIDED"` sets the fused map's uncertainty margin
//! (`FusionParams::uncertainty_sigmas`, `undecided_fraction`; default k 2, 0.75).

use parallax_geometry::{ground_from_ground, read_tum_poses_for_frames};
use parallax_lab::fidelity::{
    camera_points, ground_points, ground_pose, height_noise, height_points, match_pair, score_map,
    ScoreParams,
};
use parallax_matcher::MatcherParams;
use parallax_scene::load_scene;
use parallax_terrain::{
    FusedTerrainMap, FusionParams, GridGeometry, HeightVariance, Layer, TerrainMapper,
    TerrainParams, DEFAULT_DISPARITY_SIGMA_PX,
};

const OBSTACLE_HEIGHT_M: f64 = 0.2;
const SEEN_WITHIN_M: f64 = 6.0;

#[test]
#[ignore = "a measurement (a minute a drive), not a test: see the module docs"]
fn score_fused_drives() -> anyhow::Result<()> {
    let Ok(list) = std::env::var("PARALLAX_DRIVES") else {
        eprintln!("SKIP: set PARALLAX_DRIVES to drive directories");
        return Ok(());
    };
    let score = ScoreParams {
        band_m: 0.5,
        known_fraction: 0.5,
        obstacle_height_m: OBSTACLE_HEIGHT_M,
    };
    for drive in list.split_whitespace() {
        let dir = std::path::Path::new(drive);
        let mut frames: Vec<_> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("im0.png").is_file())
            .collect();
        frames.sort();
        let poses = read_tum_poses_for_frames(&dir.join("poses.txt"), frames.len())?;
        let params = TerrainParams::default();
        let last = ground_from_ground(&poses[0], &poses[poses.len() - 1]).translation_m();
        let rows = ((f64::from(params.depth_m) + last[1]) / f64::from(params.cell_m)).ceil();
        let geometry = GridGeometry::new(params.cell_m, 64, rows as usize, -4.0, 0.0)?;
        // PARALLAX_DRIVE_MARGINS="K,UNDECIDED" sets the fused map's uncertainty margin
        let mut fusion = FusionParams::default();
        if let Some((k, u)) = std::env::var("PARALLAX_DRIVE_MARGINS").ok().and_then(|v| {
            Some((
                v.split_once(',')?.0.parse().ok()?,
                v.split_once(',')?.1.parse().ok()?,
            ))
        }) {
            (fusion.uncertainty_sigmas, fusion.undecided_fraction) = (k, u);
        }
        let mut fused = FusedTerrainMap::with_geometry(params.clone(), geometry, fusion)?;
        let mut seen = TerrainMapper::with_geometry(
            TerrainParams {
                min_points: 1,
                ..params.clone()
            },
            geometry,
        )?;
        let mut gt_all = Vec::new();
        let mut first_known = 0;
        let mut first_scene = None;
        for (k, frame) in frames.iter().enumerate() {
            let scene = load_scene(frame)?;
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
                &MatcherParams::sgm(),
            )?;
            let pts = ground_points(&camera_points(&m.disparity, &scene.calib)?, &pose);
            let noise = height_noise(&scene.calib, &pose, DEFAULT_DISPARITY_SIGMA_PX)?
                .ok_or_else(|| anyhow::anyhow!("no noise model"))?;
            let t = ground_from_ground(&poses[0], &poses[k]);
            fused.integrate(&pts, HeightVariance::Stereo(&noise), &t)?;
            let gt_pts = ground_points(&camera_points(&gt, &scene.calib)?, &pose);
            gt_all.extend(gt_pts.iter().map(|&p| t.apply_f32(p)));
            if k == 0 {
                let mut single = TerrainMapper::new(params.clone())?;
                first_known = single
                    .map_with_variance(&pts, HeightVariance::Stereo(&noise))?
                    .class_counts()
                    .known();
                first_scene = Some(scene);
            }
        }
        let first = first_scene.ok_or_else(|| anyhow::anyhow!("no frames"))?;
        let truth_pts = first
            .height_gt
            .as_ref()
            .map(height_points)
            .ok_or_else(|| anyhow::anyhow!("no heightGT"))?;
        let mut truth_mapper = TerrainMapper::with_geometry(params.clone(), geometry)?;
        let truth = truth_mapper.map(&truth_pts).clone();
        let visible: Vec<bool> = seen
            .map(&gt_all)
            .layer(Layer::Count)
            .iter()
            .map(|&n| n >= 1.0)
            .collect();
        let map = fused.evaluate().clone();
        let s = score_map(&map, &truth, &visible, first.rocks.as_deref(), &score);
        let reach = SEEN_WITHIN_M + last[1];
        let near: Vec<_> = s.rocks_seen.iter().filter(|r| r.y_m <= reach).collect();
        let found = near.iter().filter(|r| r.detected).count();
        let known = map.class_counts().known();
        println!(
            "{drive}: {} frames, rocks >= {OBSTACLE_HEIGHT_M} m seen within {SEEN_WITHIN_M} m of a frame: {found}/{} (recall {:.3}); FA {:.4} (known range {:.1} m); known cells {known} vs first frame alone {first_known} ({:.2}x)",
            frames.len(),
            near.len(),
            found as f64 / near.len().max(1) as f64,
            s.false_alarm_rate.unwrap_or(0.0),
            s.known_range_m,
            known as f64 / first_known.max(1) as f64
        );
        for r in near.iter().filter(|r| !r.detected) {
            println!(
                "  missed rock {} at y {:.2} m, {:.3} m high (known {})",
                r.id, r.y_m, r.height_m, r.known
            );
        }
    }
    Ok(())
}
