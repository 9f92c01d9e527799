//! `parallax-lab` owns Parallax's experiments — the measurements that combine the engine,
//! the mapper, the transport and the design equations — and their figures:
//! the terrain-fidelity study, the stereo benchmark loop, the distributed measurement with
//! eq. 4 taken from `parallax-design`, and the demo's scoring and measured profile.
//! Commands in `parallax-cli` parse flags and print; the work is here.

pub mod calib_plot;
pub mod demo;
pub mod design_plots;
pub mod disparity_score;
pub mod distributed;
mod error;
pub mod fidelity;
pub mod figure;
pub mod net_plot;
pub mod stereo_bench;
pub mod terrain_input;

pub use error::LabError;
