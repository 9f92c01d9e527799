//! The robot description: `[robot]`, `[camera]` and `[compute]` sections of a robot TOML file.
//!
//! This module owns the typed description only; reading files, merging profiles and `--set`
//! overrides live in [`crate::config`], and the allowed range of every key in [`crate::schema`].

use serde::{Deserialize, Serialize};

use crate::equations;
use crate::error::DesignError;

/// A complete robot description (deserialize it, then [`Robot::validate`] it; the loaders in
/// [`crate::config`] do both).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    /// Vehicle geometry, speed and obstacle size.
    pub robot: Vehicle,
    /// Stereo camera geometry and resolution.
    pub camera: Camera,
    /// Computer: CPU, stereo latency coefficients, network and power.
    pub compute: Compute,
}

/// `[robot]`: the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// v, nominal velocity (m/s).
    pub velocity_m_s: f64,
    /// W, vehicle width (m).
    pub width_m: f64,
    /// R_min, tightest turning radius (m).
    pub min_turn_radius_m: f64,
    /// y_sensor, distance from the robot's front to the camera along y (m).
    pub sensor_to_front_m: f64,
    /// y_R, distance from the robot's front to the robot frame origin (m).
    pub origin_to_front_m: f64,
    /// h_obs, smallest obstacle height that must be detected (m).
    pub min_obstacle_height_m: f64,
    /// µ, tyre-ground friction coefficient (eq. 3); unknown when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// T_maneuver, latency of the mechanism's maneuver (s, eq. 3); unknown when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maneuver_latency_s: Option<f64>,
}

/// `[camera]`: the stereo head.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// H, camera height above the ground (m).
    pub height_m: f64,
    /// b, stereo baseline (m).
    pub baseline_m: f64,
    /// N_col, image columns.
    pub columns: u32,
    /// N_row, image rows.
    pub rows: u32,
    /// Γ, horizontal field of view (deg); when absent, the minimum allowed by eq. 9 or 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov_deg: Option<f64>,
    /// Sub-pixel denominator: 8 means Δdisp = 1/8 pixel.
    pub subpixel: u32,
    /// true: the cameras steer with the wheels (eq. 9 binds); false: eq. 10 binds too.
    pub pointed: bool,
    /// Measured disparity noise σ of the matcher (px); enables the acuity model
    /// ([`crate::acuity`], output `d_max_noise_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disparity_noise_px: Option<f64>,
    /// Measured density of the matcher: the fraction of pixels with a valid disparity
    /// (`parallax bench stereo` measures it, `parallax fit --profile` writes it); sets the
    /// acuity model's ρ ([`crate::acuity::point_density`]). When absent, the ρ fitted on
    /// the rendered rock fields.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disparity_density: Option<f64>,
}

/// `[compute]`: the stereo computer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compute {
    /// CPU clock (MHz).
    pub clock_mhz: f64,
    /// N, number of CPUs sharing the disparity rows (eq. 4).
    pub cpus: u32,
    /// α at `reference_columns` (ms/ns, eq. 5).
    pub alpha_ms_per_ns: f64,
    /// β at `reference_columns` (ms, eq. 5).
    pub beta_ms: f64,
    /// T_network of one full disparity map at `reference_columns` (ms, eq. 4).
    pub network_ms: f64,
    /// Columns of the map size at which α, β and `network_ms` were measured (eq. 8).
    pub reference_columns: u32,
    /// Rows of that map; when absent, 3/4 of `reference_columns` (eq. 7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_rows: Option<u32>,
    /// Exponent k of α, β ∝ (map size)^k; when absent, the paper's k = 1 (eq. 8). T_network
    /// always scales linearly with bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling_exponent: Option<f64>,
    /// χ, power coefficient (W·ns, eq. 16); give this or `power_w`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi_w_ns: Option<f64>,
    /// Power of one CPU at `clock_mhz` (W); give this or `chi_w_ns`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_w: Option<f64>,
    /// Response-time multiplier for terrain modelling: 1 = stereo only (eq. 6), 3 = eq. 18.
    pub terrain_factor: f64,
}

impl Compute {
    /// T_clk (ns).
    pub fn clock_period_ns(&self) -> f64 {
        equations::clock_period_ns(self.clock_mhz)
    }

    /// Rows of the reference map (eq. 7 when not given).
    pub fn reference_rows(&self) -> u32 {
        self.reference_rows
            .unwrap_or_else(|| equations::rows_for_columns(self.reference_columns))
    }

    /// χ (W·ns): given, or from `power_w` at `clock_mhz` (eq. 16).
    pub fn chi_w_ns(&self) -> f64 {
        match (self.chi_w_ns, self.power_w) {
            (Some(chi), _) => chi,
            (None, Some(p)) => equations::power_coefficient_w_ns(p, self.clock_period_ns()),
            (None, None) => f64::NAN,
        }
    }
}

impl Camera {
    /// Δdisp, the sub-pixel disparity step (px).
    pub fn disparity_step_px(&self) -> f64 {
        1.0 / f64::from(self.subpixel)
    }
}

impl Robot {
    /// This robot as TOML text (the format `--robot` reads). Checking it against the
    /// schema is [`Robot::validate`] (in [`crate::schema`], which owns the ranges).
    pub fn to_toml_string(&self) -> Result<String, DesignError> {
        toml::to_string_pretty(self).map_err(DesignError::Serialize)
    }
}
