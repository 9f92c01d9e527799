//! `parallax sweep`: a CPU catalog × number of CPUs × image resolution, each configuration
//! evaluated with [`crate::evaluate`], checked against the field of view (eq. 9/10), the detection
//! range (eq. 13) and the response-distance and power limits, ranked by power, and the Pareto
//! front of power against response distance.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::equations;
use crate::error::{from_toml_error, DesignError};
use crate::report::{evaluate, DesignReport};
use crate::robot::Robot;

/// Image widths swept by default: 80x60 … 640x480 (rows by eq. 7).
pub const DEFAULT_COLUMNS: [u32; 4] = [80, 160, 320, 640];
/// Largest number of CPUs swept by default.
pub const DEFAULT_MAX_CPUS: u32 = 8;
/// Most configurations one sweep evaluates (CPUs of the catalog × widths × CPU counts):
/// each is a full design evaluation kept in memory, so a typo such as `--max-cpus 4096`
/// with hundreds of widths is an error rather than minutes and gigabytes.
pub const MAX_CONFIGURATIONS: usize = 1_000_000;

/// A CPU catalog file: `[[cpu]]` entries.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalog {
    /// What the catalog is.
    #[serde(default)]
    pub description: Option<String>,
    /// The CPUs.
    #[serde(rename = "cpu")]
    pub cpus: Vec<CpuEntry>,
}

/// One CPU (or board): the `[compute]` keys it replaces, and where each number comes from.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpuEntry {
    /// Display name.
    pub name: String,
    /// Clock (MHz).
    pub clock_mhz: f64,
    /// α at `reference_columns` (ms/ns).
    pub alpha_ms_per_ns: f64,
    /// β at `reference_columns` (ms).
    pub beta_ms: f64,
    /// Columns at which α and β hold.
    pub reference_columns: u32,
    /// Rows at which α and β hold (eq. 7 when absent).
    #[serde(default)]
    pub reference_rows: Option<u32>,
    /// Measured map-size exponent (eq. 8's 1 when absent).
    #[serde(default)]
    pub scaling_exponent: Option<f64>,
    /// χ (W·ns); give this or `power_w`.
    #[serde(default)]
    pub chi_w_ns: Option<f64>,
    /// Power of one unit at `clock_mhz` (W); give this or `chi_w_ns`.
    #[serde(default)]
    pub power_w: Option<f64>,
    /// T_network of one full map at `reference_columns` between units (ms); the robot's when
    /// absent.
    #[serde(default)]
    pub network_ms: Option<f64>,
    /// Where the numbers come from.
    pub source: String,
    /// α and β come from a stated scaling assumption, not a measurement: every row and
    /// point of this CPU is marked so.
    #[serde(default)]
    pub assumed: bool,
}

impl Catalog {
    /// Reads and checks a catalog file.
    pub fn from_file(path: &Path) -> Result<Self, DesignError> {
        let text = std::fs::read_to_string(path).map_err(|error| DesignError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses catalog text; `file` names it in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, DesignError> {
        let catalog: Catalog = toml::from_str(text).map_err(|e| from_toml_error(file, text, &e))?;
        if catalog.cpus.is_empty() {
            return Err(DesignError::Catalog {
                file: file.to_string(),
                entry: String::new(),
                message: "no [[cpu]] entries".to_string(),
            });
        }
        Ok(catalog)
    }
}

/// The constraints of a sweep beyond eq. 9/10 and 13.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct SweepLimits {
    /// Largest acceptable D_response (m).
    pub max_d_response_m: Option<f64>,
    /// Largest acceptable computing power (W).
    pub max_power_w: Option<f64>,
}

/// What is swept.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSpace {
    /// Image widths (rows by eq. 7).
    pub columns: Vec<u32>,
    /// 1..=max_cpus CPUs.
    pub max_cpus: u32,
}

impl SweepSpace {
    /// Errors when there is nothing to sweep or when `catalog_len` CPUs × the widths ×
    /// `max_cpus` exceed [`MAX_CONFIGURATIONS`] (the per-value ranges are checked for each
    /// configured robot).
    pub fn validate(&self, catalog_len: usize) -> Result<(), DesignError> {
        if self.max_cpus == 0 || self.max_cpus > crate::schema::MAX_CPUS {
            return Err(DesignError::Rule(format!(
                "sweep: max_cpus = {}: allowed 1..={}",
                self.max_cpus,
                crate::schema::MAX_CPUS
            )));
        }
        if self.columns.is_empty() {
            return Err(DesignError::Rule(
                "sweep: no image widths (columns) to sweep".into(),
            ));
        }
        let count = catalog_len
            .saturating_mul(self.columns.len())
            .saturating_mul(self.max_cpus as usize);
        if count > MAX_CONFIGURATIONS {
            return Err(DesignError::Rule(format!(
                "sweep: {catalog_len} catalog CPUs x {} widths (columns) x {} CPU counts (max_cpus) = {count} configurations, more than {MAX_CONFIGURATIONS}: sweep fewer widths or CPUs",
                self.columns.len(),
                self.max_cpus
            )));
        }
        Ok(())
    }
}

impl Default for SweepSpace {
    fn default() -> Self {
        Self {
            columns: DEFAULT_COLUMNS.to_vec(),
            max_cpus: DEFAULT_MAX_CPUS,
        }
    }
}

/// One evaluated configuration.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Catalog entry name.
    pub cpu: String,
    /// Clock (MHz).
    pub clock_mhz: f64,
    /// N.
    pub cpus: u32,
    /// N_col.
    pub columns: u32,
    /// N_row.
    pub rows: u32,
    /// Meets every constraint.
    pub feasible: bool,
    /// The constraints it breaks.
    pub rejected_because: Vec<String>,
    /// Eq. 5 (ms).
    pub t_stereo_ms: f64,
    /// With eq. 4 and the terrain factor (ms).
    pub t_response_ms: f64,
    /// Eq. 6/18 (m).
    pub d_response_m: f64,
    /// Eq. 14 (W).
    pub power_w: f64,
    /// Eq. 12 (m).
    pub y_max_m: f64,
    /// Field of view used (deg).
    pub fov_deg: f64,
    /// Field of view required (deg).
    pub fov_required_deg: f64,
    /// The CPU's α and β are assumed, not measured (its catalog entry says so).
    pub assumed: bool,
}

/// The result of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    /// The limits applied.
    pub limits: SweepLimits,
    /// Eq. 13 target (m).
    pub y_max_required_m: f64,
    /// Number of feasible configurations.
    pub feasible_count: usize,
    /// Every configuration: feasible ones first, each group by power then D_response.
    pub configurations: Vec<SweepPoint>,
    /// Feasible configurations that no other beats in both power and D_response, by power.
    pub pareto_front: Vec<SweepPoint>,
}

/// The robot with `entry`'s compute, `cpus` CPUs and a `columns`-wide 4:3 image.
pub fn configure(robot: &Robot, entry: &CpuEntry, cpus: u32, columns: u32) -> Robot {
    let mut r = robot.clone();
    r.camera.columns = columns;
    r.camera.rows = equations::rows_for_columns(columns);
    let c = &mut r.compute;
    c.clock_mhz = entry.clock_mhz;
    c.cpus = cpus;
    c.alpha_ms_per_ns = entry.alpha_ms_per_ns;
    c.beta_ms = entry.beta_ms;
    c.reference_columns = entry.reference_columns;
    c.reference_rows = entry.reference_rows;
    c.scaling_exponent = entry.scaling_exponent;
    c.chi_w_ns = entry.chi_w_ns;
    c.power_w = entry.power_w;
    if let Some(network_ms) = entry.network_ms {
        c.network_ms = network_ms;
    } else {
        // The robot's T_network was measured at its own reference map: re-express it at the
        // entry's reference map so that eq. 8 scales it correctly.
        c.network_ms = robot.compute.network_ms
            * equations::map_size_scale(
                entry.reference_columns,
                entry
                    .reference_rows
                    .unwrap_or_else(|| equations::rows_for_columns(entry.reference_columns)),
                robot.compute.reference_columns,
                robot.compute.reference_rows(),
                1.0,
            );
    }
    r
}

fn point(entry: &CpuEntry, r: &DesignReport, limits: &SweepLimits) -> SweepPoint {
    let mut why = Vec::new();
    if !r.meets_fov {
        why.push(format!(
            "field of view {:.1} deg < {:.1} deg required (eq. 9/10)",
            r.fov_deg, r.fov_required_deg
        ));
    }
    if !r.meets_y_max {
        why.push(format!(
            "y_max {:.2} m < {:.2} m required (eq. 13)",
            r.y_max_m, r.y_max_required_m
        ));
    }
    if let Some(max) = limits.max_d_response_m.filter(|max| r.d_response_m > *max) {
        why.push(format!("D_response {:.3} m > {max} m", r.d_response_m));
    }
    if let Some(max) = limits.max_power_w.filter(|max| r.power_w > *max) {
        why.push(format!("power {:.1} W > {max} W", r.power_w));
    }
    SweepPoint {
        cpu: entry.name.clone(),
        clock_mhz: r.clock_mhz,
        cpus: r.cpus,
        columns: r.columns,
        rows: r.rows,
        feasible: why.is_empty(),
        rejected_because: why,
        t_stereo_ms: r.t_stereo_ms,
        t_response_ms: r.t_response_ms,
        d_response_m: r.d_response_m,
        power_w: r.power_w,
        y_max_m: r.y_max_m,
        fov_deg: r.fov_deg,
        fov_required_deg: r.fov_required_deg,
        assumed: entry.assumed,
    }
}

/// Evaluates every configuration; `catalog_file` names the catalog in errors.
pub fn sweep(
    robot: &Robot,
    catalog: &Catalog,
    catalog_file: &str,
    space: &SweepSpace,
    limits: &SweepLimits,
) -> Result<SweepResult, DesignError> {
    space.validate(catalog.cpus.len())?;
    let mut configurations = Vec::new();
    for entry in &catalog.cpus {
        for &columns in &space.columns {
            for cpus in 1..=space.max_cpus {
                let configured = configure(robot, entry, cpus, columns);
                configured
                    .validate()
                    .map_err(|source| DesignError::CatalogEntry {
                        file: catalog_file.to_string(),
                        entry: entry.name.clone(),
                        source: Box::new(source),
                    })?;
                configurations.push(point(entry, &evaluate(&configured), limits));
            }
        }
    }
    configurations.sort_by(|a, b| {
        b.feasible
            .cmp(&a.feasible)
            .then(a.power_w.total_cmp(&b.power_w))
            .then(a.d_response_m.total_cmp(&b.d_response_m))
    });
    let pareto_front = pareto_front(&configurations);
    Ok(SweepResult {
        limits: *limits,
        y_max_required_m: evaluate(robot).y_max_required_m,
        feasible_count: configurations.iter().filter(|p| p.feasible).count(),
        configurations,
        pareto_front,
    })
}

/// The feasible points no other feasible point beats on all three objectives at once —
/// lower power, shorter D_response, longer obstacle-detection range y_max (eq. 12) — and
/// strictly on one; by increasing power, then D_response.
pub fn pareto_front(points: &[SweepPoint]) -> Vec<SweepPoint> {
    let feasible: Vec<&SweepPoint> = points.iter().filter(|p| p.feasible).collect();
    let dominates = |a: &SweepPoint, b: &SweepPoint| {
        a.power_w <= b.power_w
            && a.d_response_m <= b.d_response_m
            && a.y_max_m >= b.y_max_m
            && (a.power_w < b.power_w || a.d_response_m < b.d_response_m || a.y_max_m > b.y_max_m)
    };
    let mut front: Vec<SweepPoint> = feasible
        .iter()
        .filter(|p| !feasible.iter().any(|q| dominates(q, p)))
        .map(|p| (*p).clone())
        .collect();
    front.sort_by(|a, b| {
        a.power_w
            .total_cmp(&b.power_w)
            .then(a.d_response_m.total_cmp(&b.d_response_m))
    });
    front
}
