//! `parallax-pipeline` owns the running loop: a [`FrameSource`] ([`Sequence`] frame
//! folders + poses, or a [`BagSource`] rosbag2 / MCAP bag) →
//! decode → stereo (one [`parallax_stereo::StereoEngine`], reused) → terrain (a map per
//! frame, and the fused map when poses are given) → sink, each stage on its own thread
//! with a bounded [`queue::FrameQueue`] between them; [`run`] returns the
//! [`LoopReport`] (JSON keys `frames_in`, `frames_out`, `dropped`, `stages`, `latency`,
//! `fps`, and `skipped`, `skip_reasons`, `source_error`, `out_bag`). [`run_source`] takes
//! any [`FrameSource`]; with [`RunOptions::out_bag`] a [`BagSink`] writes ROS 2 messages;
//! [`fuse_drive`] fuses a drive into one map written at the end ([`FusedMapSink`],
//! `parallax terrain --sequence`). A frame's buffers (its images, the engine's
//! [`parallax_stereo::FrameBuffers`]) go back to the reader once its maps are done and
//! are filled again ([`FrameSource::recycle`]): after the first frames a bag of raw
//! images runs without allocating (tests/no_allocation.rs counts it).
//!
//! The whole pipeline as a library, on the built-in rendered rock field (the same calls take
//! your own pair: `parallax_stereo::source::load_pair` and `load_calibration`):
//!
//! ```
//! use parallax_geometry::GroundPose;
//! use parallax_matcher::MatcherParams;
//! use parallax_stereo::{EngineConfig, StereoCalibration, StereoEngine, StereoPair};
//! use parallax_terrain::{TerrainMapper, TerrainParams};
//!
//! let scene = parallax_scene::builtin_scene(320, 240)?;
//! let calibration = StereoCalibration::from_geometry(&scene.calib.rectified_geometry(), "built-in");
//! let pair = StereoPair {
//!     name: "builtin".into(),
//!     left: scene.left,
//!     right: scene.right,
//!     calibration: Some(calibration),
//!     left_path: None,
//!     right_path: None,
//! };
//! let mut engine = StereoEngine::new(EngineConfig {
//!     matcher: MatcherParams { disparity_range: 64, ..MatcherParams::sgm() },
//!     ground: Some(GroundPose { camera_height_m: 1.44, tilt_deg: 25.0 }),
//!     ..EngineConfig::default()
//! })?;
//! let frame = engine.process(&pair)?;            // rectify → disparity → cloud, timed
//! let cloud = frame.cloud.expect("a calibrated pair gives a cloud");
//! let mut mapper = TerrainMapper::new(TerrainParams::default())?;
//! let counts = mapper.map(&cloud.points).class_counts();
//! assert!(counts.known() > 0);
//! for t in &frame.timings {
//!     println!("{}: {:.2} ms", t.stage, t.wall_ms());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod bag_poses;
mod bag_source;
mod drive;
mod error;
pub mod queue;
mod report;
mod run;
mod sequence;
mod sink;
mod source;

pub use bag_poses::{nearest_pose, MAX_POSE_GAP_NS};
pub use bag_source::{BagSource, BagSourceOptions, BagTopics};
pub use drive::{drive_grid, live_grid};
pub use error::PipelineError;
pub use report::{LatencySummary, LoopReport, StageSummary};
pub use run::{fuse_drive, run, run_source, run_source_with, BagOutput, RunOptions};
pub use sequence::{Sequence, SequenceFrame, FRAME_CALIB, FRAME_LEFT, FRAME_RIGHT, SEQUENCE_POSES};
pub use sink::{
    BagSink, FilesSink, FrameResult, FrameSink, FusedFrame, FusedMapSink, FusedOutput,
    FusedSummary, StereoResult, StereoSink, DEFAULT_OPTICAL_FRAME, GRID_TOPIC, MAP_TOPIC,
};
pub use source::{pair_mismatch, FrameSource, SequenceSource, SourceFrame};
