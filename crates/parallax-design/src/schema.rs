//! The schema of a robot file: every section.key, its type, whether it is required and its
//! physically allowed range. Validation of files, profiles, `--set` and in-code robots all go
//! through [`check_table`] and [`check_rules`], so each range is written once.

use crate::equations;
use crate::error::DesignError;
use crate::robot::Robot;

/// The TOML type of a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number (integers accepted).
    Float,
    /// A whole number.
    Int,
    /// true / false.
    Bool,
}

/// One end of an allowed range.
#[derive(Debug, Clone, Copy)]
pub enum Bound {
    /// The end is excluded.
    Open(f64),
    /// The end is included.
    Closed(f64),
}

/// One key of the robot file.
#[derive(Debug, Clone, Copy)]
pub struct KeySpec {
    /// `robot`, `camera` or `compute`.
    pub section: &'static str,
    /// The key inside the section.
    pub key: &'static str,
    /// Its type.
    pub kind: Kind,
    /// Whether a robot must have it.
    pub required: bool,
    /// Lower end of the allowed range.
    pub min: Option<Bound>,
    /// Upper end of the allowed range.
    pub max: Option<Bound>,
    /// Unit shown in messages.
    pub unit: &'static str,
}

/// The sections of a robot file.
pub const SECTIONS: [&str; 3] = ["robot", "camera", "compute"];

const fn spec(
    section: &'static str,
    key: &'static str,
    kind: Kind,
    required: bool,
    min: Option<Bound>,
    max: Option<Bound>,
    unit: &'static str,
) -> KeySpec {
    KeySpec {
        section,
        key,
        kind,
        required,
        min,
        max,
        unit,
    }
}

use Bound::{Closed, Open};
use Kind::{Bool, Float, Int};

/// Largest image side accepted (px).
const MAX_IMAGE_SIDE_PX: f64 = 100_000.0;
/// Most CPUs `compute.cpus` may say.
pub const MAX_CPUS: u32 = 4096;

/// Every key of a robot file with its allowed range.
pub const KEYS: &[KeySpec] = &[
    spec(
        "robot",
        "velocity_m_s",
        Float,
        true,
        Some(Closed(0.0)),
        Some(Closed(100.0)),
        "m/s",
    ),
    spec(
        "robot",
        "width_m",
        Float,
        true,
        Some(Open(0.0)),
        Some(Closed(100.0)),
        "m",
    ),
    spec(
        "robot",
        "min_turn_radius_m",
        Float,
        true,
        Some(Closed(0.0)),
        Some(Closed(10_000.0)),
        "m",
    ),
    spec(
        "robot",
        "sensor_to_front_m",
        Float,
        true,
        Some(Closed(-100.0)),
        Some(Closed(100.0)),
        "m",
    ),
    spec(
        "robot",
        "origin_to_front_m",
        Float,
        true,
        Some(Closed(-100.0)),
        Some(Closed(100.0)),
        "m",
    ),
    spec(
        "robot",
        "min_obstacle_height_m",
        Float,
        true,
        Some(Open(0.0)),
        Some(Closed(100.0)),
        "m",
    ),
    spec(
        "robot",
        "friction",
        Float,
        false,
        Some(Open(0.0)),
        Some(Closed(10.0)),
        "",
    ),
    spec(
        "robot",
        "maneuver_latency_s",
        Float,
        false,
        Some(Closed(0.0)),
        Some(Closed(3600.0)),
        "s",
    ),
    spec(
        "camera",
        "height_m",
        Float,
        true,
        Some(Open(0.0)),
        Some(Closed(1000.0)),
        "m",
    ),
    spec(
        "camera",
        "baseline_m",
        Float,
        true,
        Some(Open(0.0)),
        Some(Closed(100.0)),
        "m",
    ),
    spec(
        "camera",
        "columns",
        Int,
        true,
        Some(Closed(1.0)),
        Some(Closed(MAX_IMAGE_SIDE_PX)),
        "px",
    ),
    spec(
        "camera",
        "rows",
        Int,
        true,
        Some(Closed(1.0)),
        Some(Closed(MAX_IMAGE_SIDE_PX)),
        "px",
    ),
    spec(
        "camera",
        "fov_deg",
        Float,
        false,
        Some(Open(0.0)),
        Some(Open(180.0)),
        "deg",
    ),
    spec(
        "camera",
        "subpixel",
        Int,
        true,
        Some(Closed(1.0)),
        Some(Closed(1024.0)),
        "(1/px)",
    ),
    spec("camera", "pointed", Bool, true, None, None, ""),
    spec(
        "camera",
        "disparity_noise_px",
        Float,
        false,
        Some(Closed(0.0)),
        Some(Closed(1000.0)),
        "px",
    ),
    spec(
        "camera",
        "disparity_density",
        Float,
        false,
        Some(Open(0.0)),
        Some(Closed(1.0)),
        "(fraction of pixels with a valid disparity)",
    ),
    spec(
        "compute",
        "clock_mhz",
        Float,
        true,
        Some(Open(0.0)),
        Some(Closed(1.0e6)),
        "MHz",
    ),
    spec(
        "compute",
        "cpus",
        Int,
        true,
        Some(Closed(1.0)),
        Some(Closed(MAX_CPUS as f64)),
        "",
    ),
    spec(
        "compute",
        "alpha_ms_per_ns",
        Float,
        true,
        Some(Closed(0.0)),
        Some(Closed(1.0e9)),
        "ms/ns",
    ),
    spec(
        "compute",
        "beta_ms",
        Float,
        true,
        Some(Closed(-1.0e9)),
        Some(Closed(1.0e9)),
        "ms",
    ),
    spec(
        "compute",
        "network_ms",
        Float,
        true,
        Some(Closed(0.0)),
        Some(Closed(1.0e9)),
        "ms",
    ),
    spec(
        "compute",
        "reference_columns",
        Int,
        true,
        Some(Closed(1.0)),
        Some(Closed(MAX_IMAGE_SIDE_PX)),
        "px",
    ),
    spec(
        "compute",
        "reference_rows",
        Int,
        false,
        Some(Closed(1.0)),
        Some(Closed(MAX_IMAGE_SIDE_PX)),
        "px",
    ),
    spec(
        "compute",
        "scaling_exponent",
        Float,
        false,
        Some(Open(0.0)),
        Some(Closed(4.0)),
        "",
    ),
    spec(
        "compute",
        "chi_w_ns",
        Float,
        false,
        Some(Open(0.0)),
        Some(Closed(1.0e9)),
        "W·ns",
    ),
    spec(
        "compute",
        "power_w",
        Float,
        false,
        Some(Open(0.0)),
        Some(Closed(1.0e9)),
        "W",
    ),
    spec(
        "compute",
        "terrain_factor",
        Float,
        true,
        Some(Closed(1.0)),
        Some(Closed(1000.0)),
        "",
    ),
];

/// The spec of `section.key`, if it exists.
pub fn find(section: &str, key: &str) -> Option<&'static KeySpec> {
    KEYS.iter().find(|s| s.section == section && s.key == key)
}

/// The known keys of `section` (all keys when the section is unknown), for messages.
pub fn known_keys(section: &str) -> String {
    let in_section: Vec<String> = KEYS
        .iter()
        .filter(|s| s.section == section)
        .map(|s| format!("{}.{}", s.section, s.key))
        .collect();
    if in_section.is_empty() {
        KEYS.iter()
            .map(|s| format!("{}.{}", s.section, s.key))
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        in_section.join(", ")
    }
}

impl KeySpec {
    /// `section.key`.
    pub fn full_key(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// The allowed range as text, e.g. `0 < camera.fov_deg < 180 (deg)`.
    pub fn allowed(&self) -> String {
        let name = self.full_key();
        let int = self.kind == Int;
        let show = |x: f64| {
            if int {
                format!("{}", x as i64)
            } else {
                format!("{x}")
            }
        };
        let lower = match self.min {
            Some(Open(x)) => format!("{} < ", show(x)),
            Some(Closed(x)) => format!("{} <= ", show(x)),
            None => String::new(),
        };
        let upper = match self.max {
            Some(Open(x)) => format!(" < {}", show(x)),
            Some(Closed(x)) => format!(" <= {}", show(x)),
            None => String::new(),
        };
        let kind = match self.kind {
            Int => " (an integer)",
            Bool => " (true or false)",
            Float => "",
        };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("{lower}{name}{upper}{unit}{kind}")
    }

    fn in_range(&self, x: f64) -> bool {
        let lower_ok = match self.min {
            Some(Open(m)) => x > m,
            Some(Closed(m)) => x >= m,
            None => true,
        };
        let upper_ok = match self.max {
            Some(Open(m)) => x < m,
            Some(Closed(m)) => x <= m,
            None => true,
        };
        x.is_finite() && lower_ok && upper_ok
    }

    /// Checks the type and range of `value`; `origin` says where it came from. Returns the value
    /// normalised to the key's type (integers become floats for `Float` keys).
    pub fn check(&self, value: &toml::Value, origin: &str) -> Result<toml::Value, DesignError> {
        let wrong_type = || DesignError::WrongType {
            key: self.full_key(),
            origin: origin.to_string(),
            expected: match self.kind {
                Float => "a number".to_string(),
                Int => "an integer".to_string(),
                Bool => "true or false".to_string(),
            },
            found: format!("{} `{value}`", value.type_str()),
        };
        let (number, normalised) = match (self.kind, value) {
            (Bool, toml::Value::Boolean(_)) => return Ok(value.clone()),
            (Float, toml::Value::Float(x)) => (*x, toml::Value::Float(*x)),
            (Float, toml::Value::Integer(i)) => (*i as f64, toml::Value::Float(*i as f64)),
            (Int, toml::Value::Integer(i)) => (*i as f64, value.clone()),
            _ => return Err(wrong_type()),
        };
        if self.in_range(number) {
            Ok(normalised)
        } else {
            Err(DesignError::OutOfRange {
                key: self.full_key(),
                value: value.to_string(),
                origin: origin.to_string(),
                allowed: self.allowed(),
            })
        }
    }
}

/// Checks every key of a `[robot] [camera] [compute]` table: known, right type, in range, and
/// every required key present. `origin(key)` names where `key`'s value came from.
pub fn check_table(
    table: &toml::Table,
    origin: &dyn Fn(&str) -> String,
) -> Result<(), DesignError> {
    for section in SECTIONS {
        let Some(entries) = table.get(section).and_then(toml::Value::as_table) else {
            continue;
        };
        for (key, value) in entries {
            let full = format!("{section}.{key}");
            let spec = find(section, key).ok_or_else(|| DesignError::UnknownKey {
                key: full.clone(),
                origin: origin(&full),
                known: known_keys(section),
            })?;
            spec.check(value, &origin(&full))?;
        }
    }
    for spec in KEYS.iter().filter(|s| s.required) {
        let present = table
            .get(spec.section)
            .and_then(toml::Value::as_table)
            .is_some_and(|t| t.contains_key(spec.key));
        if !present {
            return Err(DesignError::Missing {
                key: spec.full_key(),
                hint: format!("allowed {}", spec.allowed()),
            });
        }
    }
    Ok(())
}

impl Robot {
    /// Checks every key against its allowed range ([`KEYS`], via [`check_table`]) and the
    /// rules that tie keys together ([`check_rules`]); the error names the key and the
    /// allowed range.
    pub fn validate(&self) -> Result<(), DesignError> {
        let table = toml::Table::try_from(self).map_err(DesignError::Serialize)?;
        check_table(&table, &|_key| "value".to_string())?;
        check_rules(self)
    }
}

/// Rules that tie keys together: power given exactly one way, and a positive stereo time.
pub fn check_rules(robot: &Robot) -> Result<(), DesignError> {
    let compute = &robot.compute;
    match (compute.chi_w_ns, compute.power_w) {
        (Some(_), Some(_)) => {
            return Err(DesignError::Rule(
                "give either `compute.chi_w_ns` or `compute.power_w`, not both".to_string(),
            ))
        }
        (None, None) => {
            return Err(DesignError::Rule(
                "missing key `compute.chi_w_ns` or `compute.power_w` (power of one CPU at \
                 compute.clock_mhz, W): one of them is required"
                    .to_string(),
            ))
        }
        _ => {}
    }
    let t_stereo_ref_ms = equations::stereo_time_ms(
        compute.alpha_ms_per_ns,
        compute.clock_period_ns(),
        compute.beta_ms,
    );
    if t_stereo_ref_ms <= 0.0 {
        return Err(DesignError::Rule(format!(
            "`compute.alpha_ms_per_ns` · T_clk + `compute.beta_ms` = {t_stereo_ref_ms} ms at \
             compute.clock_mhz = {}: the stereo time (eq. 5) must be > 0 ms",
            compute.clock_mhz
        )));
    }
    Ok(())
}
