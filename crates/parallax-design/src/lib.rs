//! `parallax-design`: the paper's configuration equations (eq. 1-18) as a design tool.
//!
//! - [`equations`]: every equation, once, as a pure function with units in its names;
//! - [`Robot`] (with [`robot`], [`schema`], [`config`]): the robot TOML description, its allowed
//!   ranges, and loading with profiles and `--set` overrides;
//! - [`evaluate`] → [`DesignReport`]: all performance parameters of one configuration;
//! - [`presets::hyperion`]: the paper's robot;
//! - [`sweep`]: CPU catalog × CPU count × resolution, feasibility and the Pareto front;
//! - [`acuity`]: detection range under measured disparity noise and density;
//! - [`compare`]: configurations side by side (e.g. one profile per matcher).

pub mod acuity;
pub mod compare;
pub mod config;
pub mod equations;
pub mod error;
pub mod presets;
pub mod report;
pub mod robot;
pub mod schema;
pub mod sweep;

pub use compare::{evaluate_alternatives, format_comparison, ComparedReport};
pub use config::{load_alternatives, load_robot, Alternative, RobotLoader};
pub use error::DesignError;
pub use report::{evaluate, format_report, DesignReport};
pub use robot::{Camera, Compute, Robot, Vehicle};
