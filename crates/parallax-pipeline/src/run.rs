//! The loop: a reader thread (decode, and in real time the recorded pace), a stereo thread
//! (one engine, so the rectifier's maps and the matcher's buffers are built once), and a
//! terrain thread that also writes the frame's files; bounded queues between them, so the
//! stages overlap and the loop runs at its slowest stage's rate.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use parallax_geometry::{ground_from_ground, GroundFromCamera};
use parallax_ros::convert::DisparityRange;
use parallax_stereo::{EngineConfig, FrameBuffers, StereoEngine};
use parallax_terrain::{
    FusedTerrainMap, FusionParams, HeightVariance, RenderOptions, StereoErrorModel,
    StereoHeightNoise, TerrainMapper, TerrainParams,
};

use crate::error::PipelineError;
use crate::queue::FrameQueue;
use crate::report::{latency_summary, stage_summary, LoopReport};
use crate::sequence::Sequence;
use crate::sink::{
    BagSink, FilesSink, FrameResult, FrameSink, FusedFrame, FusedMapSink, FusedOutput,
    FusedSummary, StereoResult, StereoSink,
};
use crate::source::{FrameSource, SequenceSource, SourceFrame};

/// How the loop runs.
#[derive(Clone)]
pub struct RunOptions {
    /// The engine; its `ground` pose (the camera mount) is required for the maps.
    pub engine: EngineConfig,
    pub terrain: TerrainParams,
    /// The fused map's options (gate, window, its uncertainty margin), when one is made.
    pub fusion: FusionParams,
    pub render: RenderOptions,
    /// The matcher's sub-pixel noise for the maps' height variance, px.
    pub disparity_sigma_px: f64,
    /// Replay at the recorded pace, dropping the oldest waiting frame when a stage falls
    /// behind (counted); otherwise as fast as possible with nothing dropped.
    pub realtime: bool,
    /// The frames' rate, replacing their pose stamps (`None`: the stamps, else 10 fps).
    pub fps: Option<f64>,
    /// Frames waiting between two stages.
    pub queue_capacity: usize,
    /// Per-frame files (OUT/<frame>/disparity.pfm and the map files), if given.
    pub out: Option<PathBuf>,
    /// A bag of the frames' disparity, cloud and map messages, if given.
    pub out_bag: Option<BagOutput>,
}

/// Where `--out-bag` writes, and the namespace of its disparity and cloud topics.
#[derive(Clone, Debug)]
pub struct BagOutput {
    pub path: PathBuf,
    pub namespace: String,
}

/// A frame between stages: the source's frame, the instant it arrived, and the engine's
/// output buffers. After the terrain stage it goes back to the reader (a bounded pool), so
/// its images, names, disparity and cloud are filled again instead of allocated.
struct Slot {
    frame: SourceFrame,
    arrived: Instant,
    out: FrameBuffers,
    stereo_ms: f64,
}

/// The reader's decode times, the error that ended its source early, its skips.
type ReaderOut = (
    Vec<f64>,
    Option<String>,
    std::collections::BTreeMap<String, usize>,
    usize,
);

/// The terrain stage's samples: its own times, the stereo times and the latencies, ms.
type TerrainSamples = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Runs `sequence` through the loop (see [`run_source`]).
pub fn run(
    sequence: &Sequence,
    options: &RunOptions,
    on_frame: &(dyn Fn(usize, usize, usize, f64) + Sync),
) -> Result<LoopReport, PipelineError> {
    run_source(
        &mut SequenceSource::new(sequence, options.fps),
        options,
        on_frame,
    )
}

/// Fuses a drive (a source with poses) into one map through the loop and writes it to
/// `out` at the end, in the first frame's ground frame (`parallax terrain --sequence`);
/// `on_frame` is told each frame's part. Errors when the source has no poses or the
/// source stopped early (the map of the frames before it is written).
pub fn fuse_drive(
    source: &mut dyn FrameSource,
    options: &RunOptions,
    out: FusedOutput,
    on_frame: Box<dyn FnMut(&FusedFrame<'_>) + Send>,
) -> Result<(LoopReport, FusedSummary), PipelineError> {
    let name = source.describe();
    let no_poses = || PipelineError::Sequence {
        path: PathBuf::from(&name),
        problem: "no poses: a fused map needs one per frame".into(),
    };
    if source.drive_poses().is_none_or(|p| p.is_empty()) {
        return Err(no_poses());
    }
    let slot = Arc::new(Mutex::new(None));
    let sink = FusedMapSink::new(out, on_frame, slot.clone());
    let report = run_source_with(
        source,
        options,
        Vec::new(),
        vec![Box::new(sink)],
        &|_, _, _, _| {},
    )?;
    if let Some(problem) = &report.source_error {
        return Err(PipelineError::Sequence {
            path: PathBuf::from(&name),
            problem: problem.clone(),
        });
    }
    let summary = slot.lock().unwrap_or_else(|p| p.into_inner()).take();
    summary.map(|s| (report, s)).ok_or_else(no_poses)
}

/// Runs a source's frames through the loop; `on_frame(frames_out, frames_total, dropped,
/// latency_ms)` is called as each frame's map is done (progress lines). An error that ends
/// the source early (a corrupt bag, a frame that cannot be read) does not fail the run: the
/// frames before it go through, the outputs are completed, and the report's
/// `source_error` says what stopped it.
pub fn run_source(
    source: &mut dyn FrameSource,
    options: &RunOptions,
    on_frame: &(dyn Fn(usize, usize, usize, f64) + Sync),
) -> Result<LoopReport, PipelineError> {
    run_source_with(source, options, Vec::new(), Vec::new(), on_frame)
}

/// [`run_source`] with more sinks (a live node's publishers): `stereo_sinks` take each
/// frame's disparity on the stereo thread as soon as it is matched (before its maps, so
/// a disparity consumer does not wait for the terrain stage), `extra_sinks` each frame's
/// whole result after the options' own sinks. The fused map is made when the source has
/// poses and `--out-bag` or an extra sink is given.
pub fn run_source_with(
    source: &mut dyn FrameSource,
    options: &RunOptions,
    mut stereo_sinks: Vec<Box<dyn StereoSink>>,
    extra_sinks: Vec<Box<dyn FrameSink>>,
    on_frame: &(dyn Fn(usize, usize, usize, f64) + Sync),
) -> Result<LoopReport, PipelineError> {
    let source_name = source.describe();
    let pose = options
        .engine
        .ground
        .ok_or_else(|| PipelineError::Sequence {
            path: PathBuf::from(&source_name),
            problem: "the maps need the camera mount (--camera-height-m and --tilt-deg)".into(),
        })?;
    let ground_from_camera = GroundFromCamera::from_pose(&pose)?;
    // check the settings before any thread starts
    StereoEngine::new(options.engine.clone()).map_err(|source| PipelineError::Stereo {
        frame: "(settings)".into(),
        source,
    })?;
    // the cloud in the camera frame, then moved to the ground frame as `parallax terrain`
    // moves it (`GroundFromCamera::apply_in_place`), so a frame's map is that command's
    let mut engine = StereoEngine::new(EngineConfig {
        ground: None,
        ..options.engine.clone()
    })
    .map_err(|source| PipelineError::Stereo {
        frame: "(settings)".into(),
        source,
    })?;
    let mut mapper =
        TerrainMapper::new(options.terrain.clone()).map_err(|source| PipelineError::Terrain {
            frame: "(settings)".into(),
            source,
        })?;
    let mut sinks: Vec<Box<dyn FrameSink>> = Vec::new();
    if let Some(out) = &options.out {
        sinks.push(Box::new(FilesSink {
            out: out.clone(),
            terrain: options.terrain.clone(),
            // the map files' patch side, as `parallax terrain` passes it
            patch: 2 * mapper.patch_radius_cells() + 1,
            render: options.render.clone(),
        }));
    }
    // the fused map, in the first pose's ground frame over the drive's grid, when the
    // source has poses and a bag takes it
    let settings_err = |source| PipelineError::Terrain {
        frame: "(settings)".into(),
        source,
    };
    let wants_fused = options.out_bag.is_some() || !extra_sinks.is_empty();
    let grid = match wants_fused {
        true => source.fused_grid(&options.terrain),
        false => None,
    };
    let mut fused = match grid {
        Some(grid) => {
            let grid = grid.map_err(settings_err)?;
            let map = FusedTerrainMap::with_geometry(
                options.terrain.clone(),
                grid,
                options.fusion.clone(),
            )
            .map_err(settings_err)?;
            // the drive's first pose when known ahead, else the first frame's
            let first = source.drive_poses().and_then(|p| p.first().copied());
            Some((first, map))
        }
        None => None,
    };
    if let Some(bag) = &options.out_bag {
        let m = &options.engine.matcher;
        let range = DisparityRange::of_search(m.min_disparity, m.disparity_range);
        sinks.push(Box::new(BagSink::create(
            &bag.path,
            &bag.namespace,
            range,
            fused.is_some(),
        )?));
    }
    sinks.extend(extra_sinks);
    let cap = options.queue_capacity.max(1);
    let to_stereo = Arc::new(FrameQueue::<Slot>::new(cap));
    let to_terrain = Arc::new(FrameQueue::<Slot>::new(cap));
    // done frames back to the reader: as many as can be in flight (two queues, a frame
    // in each stage)
    let returned = FrameQueue::<Slot>::new(2 * cap + 3);
    let start = Instant::now();
    let n = source.len_hint();
    std::thread::scope(|scope| {
        let reader = scope.spawn(|| -> Result<ReaderOut, PipelineError> {
            let source = source; // the reader thread owns the source
            let mut decode_ms = Vec::with_capacity(n);
            let mut source_error = None;
            let mut outs: Vec<FrameBuffers> = Vec::new();
            loop {
                while let Some(done) = returned.try_pop() {
                    source.recycle(done.frame);
                    outs.push(done.out);
                }
                let t = Instant::now();
                let frame = match source.next_frame() {
                    None => break,
                    Some(Ok(frame)) => frame,
                    Some(Err(e)) => {
                        // the frames before it go on; the report says what stopped the source
                        source_error = Some(e.to_string());
                        break;
                    }
                };
                decode_ms.push(source.last_decode_ms().unwrap_or_else(|| ms(t.elapsed())));
                if options.realtime {
                    // stamps count from the first frame (0 s): no second load of frame 0 for its stamp
                    let due = Duration::from_secs_f64(frame.stamp_s.max(0.0));
                    if let Some(wait) = due.checked_sub(start.elapsed()) {
                        std::thread::sleep(wait);
                    }
                }
                let item = Slot {
                    frame,
                    arrived: Instant::now(),
                    out: outs.pop().unwrap_or_default(),
                    stereo_ms: 0.0,
                };
                let open = if options.realtime {
                    to_stereo.push_dropping_oldest(item)
                } else {
                    to_stereo.push(item)
                };
                if !open {
                    break;
                }
            }
            to_stereo.close();
            Ok((decode_ms, source_error, source.skipped(), source.dropped()))
        });
        let stereo = scope.spawn(|| -> Result<(), PipelineError> {
            let result = (|| {
                while let Some(mut item) = to_stereo.pop() {
                    let t = Instant::now();
                    let f = &item.frame;
                    engine
                        .process_into(&f.pair, &mut item.out)
                        .map_err(|source| PipelineError::Stereo {
                            frame: f.name.clone(),
                            source,
                        })?;
                    let Some(geometry) = &item.out.geometry else {
                        return Err(PipelineError::Sequence {
                            path: PathBuf::from(&source_name).join(&f.name),
                            problem:
                                "the calibration gives no rectified geometry (no metric cloud)"
                                    .into(),
                        });
                    };
                    ground_from_camera.apply_in_place(&mut item.out.cloud.points);
                    item.stereo_ms = ms(t.elapsed());
                    for sink in stereo_sinks.iter_mut() {
                        sink.write(&StereoResult {
                            name: &f.name,
                            stamp_ns: f.stamp_ns,
                            frame_id: &f.frame_id,
                            disparity: &item.out.disparity,
                            geometry,
                        })?;
                    }
                    let open = if options.realtime {
                        to_terrain.push_dropping_oldest(item)
                    } else {
                        to_terrain.push(item)
                    };
                    if !open {
                        break;
                    }
                }
                Ok(())
            })();
            to_terrain.close();
            // unblock the reader if this stage failed
            to_stereo.close();
            result
        });
        let terrain = (|| -> Result<TerrainSamples, PipelineError> {
            let (mut terrain_ms, mut stereo_ms, mut latency_ms) = (
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
            );
            while let Some(slot) = to_terrain.pop() {
                let t = Instant::now();
                let (f, out) = (&slot.frame, &slot.out);
                let terrain_err = |source| PipelineError::Terrain {
                    frame: f.name.clone(),
                    source,
                };
                // the stereo stage sent only frames with a geometry
                let Some(geometry) = &out.geometry else {
                    continue;
                };
                let points = &out.cloud.points[..];
                let model = StereoErrorModel {
                    focal_px: geometry.f_px,
                    baseline_m: geometry.baseline_m,
                    disparity_sigma_px: options.disparity_sigma_px,
                };
                let noise =
                    StereoHeightNoise::new(&model, &ground_from_camera).map_err(terrain_err)?;
                let map = mapper
                    .map_with_variance(points, HeightVariance::Stereo(&noise))
                    .map_err(terrain_err)?;
                let (fused_map, fusion) = match (&mut fused, &f.pose) {
                    (Some((first, fused)), Some(pose)) => {
                        // the map's frame is the first pose's ground frame
                        let first = *first.get_or_insert(*pose);
                        let map_from_frame = ground_from_ground(&first, pose);
                        let stats = fused
                            .integrate(points, HeightVariance::Stereo(&noise), &map_from_frame)
                            .map_err(terrain_err)?;
                        (Some(fused.evaluate()), Some(stats))
                    }
                    _ => (None, None),
                };
                let result = FrameResult {
                    name: &f.name,
                    stamp_ns: f.stamp_ns,
                    frame_id: &f.frame_id,
                    disparity: &out.disparity,
                    geometry,
                    map,
                    fused: fused_map,
                    fusion,
                };
                for sink in sinks.iter_mut() {
                    sink.write(&result)?;
                }
                terrain_ms.push(ms(t.elapsed()));
                stereo_ms.push(slot.stereo_ms);
                let latency = ms(slot.arrived.elapsed());
                latency_ms.push(latency);
                on_frame(
                    latency_ms.len(),
                    n,
                    to_stereo.dropped() + to_terrain.dropped(),
                    latency,
                );
                // back to the reader's pool (dropped when the pool is full)
                let _ = returned.offer(slot);
            }
            Ok((terrain_ms, stereo_ms, latency_ms))
        })();
        // a failed terrain stage stops the others
        to_terrain.close();
        to_stereo.close();
        let stereo_result = stereo
            .join()
            .map_err(|_| PipelineError::StageLost { stage: "stereo" })?;
        let (decode_ms, source_error, skip_reasons, source_dropped) = reader
            .join()
            .map_err(|_| PipelineError::StageLost { stage: "decode" })??;
        let (terrain_ms, stereo_ms, latency_ms) = terrain?;
        stereo_result?;
        if let Some((_, fused)) = &mut fused {
            for sink in sinks.iter_mut() {
                sink.finish_fused(fused)?;
            }
        }
        let mut out_bag = None;
        for sink in sinks {
            let counts = sink.finish()?;
            if !counts.is_empty() {
                out_bag = Some(counts);
            }
        }

        let wall_s = start.elapsed().as_secs_f64();
        let stages = vec![
            stage_summary("decode", &decode_ms),
            stage_summary("stereo", &stereo_ms),
            stage_summary("terrain", &terrain_ms),
        ];
        let slowest = stages.iter().map(|s| s.median_ms).fold(0.0, f64::max);
        Ok(LoopReport {
            frames_in: decode_ms.len(),
            frames_out: latency_ms.len(),
            dropped: to_stereo.dropped() + to_terrain.dropped() + source_dropped,
            realtime: options.realtime,
            latency: latency_summary(&latency_ms),
            fps: latency_ms.len() as f64 / wall_s.max(1e-9),
            wall_s,
            slowest_stage_fps: if slowest > 0.0 { 1e3 / slowest } else { 0.0 },
            stages,
            skipped: skip_reasons.values().sum(),
            skip_reasons,
            source_error,
            out_bag,
        })
    })
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
