//! `parallax-pipeline` owns the running loop: [`Sequence`] (frame folders + poses) →
//! decode → stereo (one [`parallax_stereo::StereoEngine`], reused) → terrain (a map per
//! frame, and the fused map when poses are given) → sink, each stage on its own thread
//! with a bounded [`queue::FrameQueue`] between them; [`run`] returns the
//! [`LoopReport`] (JSON keys `frames_in`, `frames_out`, `dropped`, `stages`, `latency`,
//! `fps`).

mod error;
pub mod queue;
mod report;
mod run;
mod sequence;

pub use error::PipelineError;
pub use report::{LatencySummary, LoopReport, StageSummary};
pub use run::{run, RunOptions};
pub use sequence::{Sequence, SequenceFrame, FRAME_CALIB, FRAME_LEFT, FRAME_RIGHT, SEQUENCE_POSES};
