//! Built-in robots. `hyperion` is the paper's robot (CMU, Arctic 2001) with the values of
//! SPEC.md's case study; `presets/hyperion.toml` is the same robot as a file to copy and edit.
//!
//! Assumptions where the paper gives no value (stated, not measured):
//! - friction µ = 0.5 ([`HYPERION_FRICTION_ASSUMED`]): a typical tyre coefficient on packed snow
//!   and tundra, the terrain of Hyperion's Arctic mission;
//! - T_maneuver = 0.5 s ([`HYPERION_MANEUVER_LATENCY_S_ASSUMED`]): the time for a skid-steered
//!   or Ackermann vehicle at walking speed to begin a turning maneuver once commanded.
//!
//! Both only feed eq. 3 (maneuver coefficient); at v = 0.3 m/s Hyperion is deeply kinematic for
//! any plausible value (s < 1 needs µ (T_response + T_maneuver) > 0.015 s).

use crate::equations::{PAPER_ALPHA_MS_PER_NS, PAPER_BETA_MS, PAPER_REFERENCE_COLUMNS};
use crate::error::DesignError;
use crate::robot::{Camera, Compute, Robot, Vehicle};

/// Names accepted by [`by_name`] and `--preset`.
pub const NAMES: [&str; 1] = ["hyperion"];
/// Assumed friction coefficient on snow/tundra (the paper gives none).
pub const HYPERION_FRICTION_ASSUMED: f64 = 0.5;
/// Assumed maneuver latency, s (the paper gives none).
pub const HYPERION_MANEUVER_LATENCY_S_ASSUMED: f64 = 0.5;
/// T_network of one 320x240 map over 100 Mbit/s Ethernet with IPC (Table 3), ms.
pub const HYPERION_NETWORK_MS: f64 = 46.0;
/// Hyperion's 500 MHz Mobile Pentium III board under normal load (Section 7), W.
pub const HYPERION_BOARD_POWER_W: f64 = 21.0;
/// H, Hyperion's camera height above the ground (SPEC case study), m.
pub const HYPERION_CAMERA_HEIGHT_M: f64 = 1.44;
/// b, Hyperion's stereo baseline (SPEC case study), m.
pub const HYPERION_BASELINE_M: f64 = 0.20;
/// Γ, Hyperion's horizontal field of view as the paper states it, deg: eq. 20 (eq. 9 with
/// D_response = 0, the widest case) rounded to 0.1°. The preset leaves `camera.fov_deg`
/// unset, so `parallax design` uses the unrounded eq. 9 value; renderers of Hyperion's view
/// use this one.
pub const HYPERION_FOV_DEG: f64 = 62.6;

/// The Hyperion robot of the paper's case study.
pub fn hyperion() -> Robot {
    Robot {
        robot: Vehicle {
            velocity_m_s: 0.3,
            width_m: 1.75,
            min_turn_radius_m: 2.5,
            sensor_to_front_m: 0.0,
            origin_to_front_m: 1.0,
            min_obstacle_height_m: 0.2,
            friction: Some(HYPERION_FRICTION_ASSUMED),
            maneuver_latency_s: Some(HYPERION_MANEUVER_LATENCY_S_ASSUMED),
        },
        camera: Camera {
            height_m: HYPERION_CAMERA_HEIGHT_M,
            baseline_m: HYPERION_BASELINE_M,
            columns: PAPER_REFERENCE_COLUMNS,
            rows: 240,
            fov_deg: None,
            subpixel: 8,
            pointed: true,
            disparity_noise_px: None,
            disparity_density: None,
        },
        compute: Compute {
            clock_mhz: 500.0,
            cpus: 1,
            alpha_ms_per_ns: PAPER_ALPHA_MS_PER_NS,
            beta_ms: PAPER_BETA_MS,
            network_ms: HYPERION_NETWORK_MS,
            reference_columns: PAPER_REFERENCE_COLUMNS,
            reference_rows: None,
            scaling_exponent: None,
            chi_w_ns: None,
            power_w: Some(HYPERION_BOARD_POWER_W),
            terrain_factor: 1.0,
        },
    }
}

/// The preset called `name`.
pub fn by_name(name: &str) -> Result<Robot, DesignError> {
    match name {
        "hyperion" => Ok(hyperion()),
        other => Err(DesignError::UnknownPreset {
            name: other.to_string(),
            known: NAMES.join(", "),
        }),
    }
}
