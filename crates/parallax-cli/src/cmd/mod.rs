//! One module per command; each owns its clap arguments and its `run`.

pub mod bench_net;
pub mod bench_stereo;
pub mod calib;
pub mod calibrate;
pub mod cloud;
pub mod demo;
pub mod design;
pub mod disparity;
pub mod distributed;
pub mod fidelity;
pub mod fit;
pub mod keys;
pub mod rectify;
pub mod render;
pub mod ros2;
pub mod run;
pub mod terrain;
pub mod terrain_sequence;
pub mod worker;

/// `parallax bench …`
#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Time each stereo stage 100 times and keep the minimum (paper Table 2).
    Stereo(bench_stereo::Args),
    /// Ping-pong message latency over Zenoh or raw TCP (paper Figure 4).
    Net(bench_net::Args),
}
