//! `parallax terrain --sequence DIR`: one map fused over a drive. The frames go through
//! `parallax_pipeline` (the loop of `parallax run`: each frame folder matched and
//! reprojected to the ground frame, moved through its pose into the first frame's ground
//! frame and Kalman-fused into one `FusedTerrainMap`), which writes the map with the
//! single-frame files plus `variance.pfm`; this command checks the flags and prints.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context};
use parallax_matcher::Algorithm;
use parallax_pipeline::{
    fuse_drive, FusedFrame, FusedOutput, RunOptions, Sequence, SequenceSource, SEQUENCE_POSES,
};
use parallax_stereo::EngineConfig;

use super::terrain::Args;

pub fn run(args: &Args, dir: &Path) -> anyhow::Result<()> {
    if args.overlay || args.fit_ground || args.disparity.is_some() {
        bail!("--sequence takes each frame's pair: drop --overlay, --fit-ground and --disparity");
    }
    let Some(pose) = args.pose.pose_if_both()? else {
        bail!("--sequence needs --camera-height-m and --tilt-deg (the cameras' mount over the ground)");
    };
    let mut sequence = Sequence::open(dir, args.poses.as_deref()).with_context(|| {
        let poses = args
            .poses
            .clone()
            .unwrap_or_else(|| dir.join(SEQUENCE_POSES));
        format!(
            "--sequence {} with --poses {}",
            dir.display(),
            poses.display()
        )
    })?;
    let Some(poses) = &sequence.poses else {
        bail!(
            "--sequence {}: no poses ({} is missing; give --poses FILE, TUM, one per frame)",
            dir.display(),
            dir.join(SEQUENCE_POSES).display()
        );
    };
    sequence.decimation = args.preprocess.decimate;
    let mut render = args.map.render_options()?;
    render.caption = Some(format!(
        "Parallax map fused over the drive {} (first frame's ground frame): Parallax {} disparity",
        dir.display(),
        args.matcher.params(Algorithm::Sgm).algorithm.display_name()
    ));
    args.map.mapper()?; // the options, checked with their flags' names
    let grid = parallax_pipeline::drive_grid(&args.map.params(), poses)
        .context("the drive's grid (--cell-m/--extent-m and the poses' extent)")?;
    render
        .image_size(&grid)
        .with_context(|| format!("--px-per-cell {}", args.map.px_per_cell))?;
    let options = RunOptions {
        engine: EngineConfig {
            matcher: args.matcher.params(Algorithm::Sgm),
            alpha: args.preprocess.alpha(),
            cloud: true,
            ground: Some(pose),
            cloud_intensity: false,
            max_range_m: None,
        },
        terrain: args.map.params(),
        fusion: args.map.fusion_params(),
        render: render.clone(),
        disparity_sigma_px: args.map.matcher_sigma_px(),
        realtime: false,
        fps: None,
        queue_capacity: 2,
        out: None,
        out_bag: None,
    };
    let out = FusedOutput {
        dir: args.out.clone(),
        render,
        all_layers: args.all_layers,
    };
    let total = sequence.len();
    let progress = Box::new(move |f: &FusedFrame<'_>| {
        let s = &f.stats;
        eprintln!(
            "frame {}/{total} {}: {} points in the map, cells {} new, {} fused, {} replaced, {} rejected ({:.0} ms)",
            f.index,
            f.name,
            s.points_binned,
            s.cells_new,
            s.cells_fused,
            s.cells_replaced,
            s.cells_rejected,
            f.ms
        );
    });
    let start = Instant::now();
    let (_, summary) = fuse_drive(
        &mut SequenceSource::new(&sequence, None),
        &options,
        out,
        progress,
    )
    .with_context(|| format!("--sequence {}", dir.display()))?;
    let g = &summary.geometry;
    let c = &summary.counts;
    outln!(
        "fused map: {} frames, {}x{} cells of {} m (x {:.2}..{:.2} m, y {:.2}..{:.2} m, first frame's ground frame)",
        summary.frames,
        g.cols,
        g.rows,
        g.cell_m,
        g.x_min_m,
        g.x_max_m(),
        g.y_min_m,
        g.y_max_m()
    );
    outln!(
        "cells:       safe {}, somewhat safe {}, unsafe {}, unknown {} (known {}; first frame alone {})",
        c.safe,
        c.somewhat_safe,
        c.r#unsafe,
        c.unknown,
        c.known(),
        summary.first_frame_known
    );
    outln!("total:       {:.2} s", start.elapsed().as_secs_f64());
    if !summary.layer_files.is_empty() {
        outln!("wrote {}/layer-*.pfm", args.out.display());
    }
    outln!(
        "wrote {} (+ goodness.pfm, elevation.pfm, count.pfm, map.json, {})",
        summary.files.map.png.display(),
        summary.files.variance_pfm.display()
    );
    Ok(())
}
