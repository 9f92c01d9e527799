//! Configurations side by side — typically one `parallax fit` profile per matcher (block
//! matching against semi-global matching): what each costs in response distance and buys in
//! known and detection range (the acuity model with each matcher's measured density as ρ).

use serde::Serialize;

use crate::config::Alternative;
use crate::report::{evaluate, DesignReport};

/// One evaluated alternative (`parallax design --compare`'s JSON `compare` entries).
#[derive(Debug, Clone, Serialize)]
pub struct ComparedReport {
    /// The profile's algorithm, or its file stem.
    pub label: String,
    /// `[fit] algorithm` of the profile, when given.
    pub algorithm: Option<String>,
    /// The profile file that made the difference (empty for a robot without a profile).
    pub profile: String,
    /// The whole report of this configuration.
    #[serde(flatten)]
    pub report: DesignReport,
}

/// Evaluates every alternative.
pub fn evaluate_alternatives(alternatives: &[Alternative]) -> Vec<ComparedReport> {
    alternatives
        .iter()
        .map(|a| ComparedReport {
            label: a.label.clone(),
            algorithm: a.algorithm.clone(),
            profile: a.profile.clone(),
            report: evaluate(&a.robot),
        })
        .collect()
}

/// The comparison table, then each alternative against the first: the change in response
/// distance (its cost) and in known and detection range (what it buys).
pub fn format_comparison(reports: &[ComparedReport]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Compared (acuity model: {:.1} cm cells need {} points; rho from each profile's camera.disparity_density):",
        crate::acuity::DESIGN_MAP_CELL_M * 100.0,
        crate::acuity::DESIGN_MIN_POINTS
    );
    let _ = writeln!(
        out,
        "  {:<10} {:>8} {:>6} {:>10} {:>12} {:>10} {:>12} {:>11}  profile",
        "matcher",
        "density",
        "rho",
        "T_stereo",
        "D_response",
        "known y",
        "acuity y_max",
        "eq.12 y_max"
    );
    let _ = writeln!(
        out,
        "  {:<10} {:>8} {:>6} {:>10} {:>12} {:>10} {:>12} {:>11}",
        "", "", "", "ms", "cm", "m", "m", "m"
    );
    for c in reports {
        let r = &c.report;
        let _ = writeln!(
            out,
            "  {:<10} {:>8} {:>6.3} {:>10.1} {:>12.2} {:>10.2} {:>12.2} {:>11.2}  {}",
            c.label,
            r.disparity_density
                .map_or("fitted".to_string(), |p| format!("{:.1} %", 100.0 * p)),
            r.point_density,
            r.t_stereo_ms,
            r.d_response_m * 100.0,
            r.known_range_acuity_m,
            r.y_max_acuity_m,
            r.y_max_m,
            if c.profile.is_empty() {
                "-"
            } else {
                &c.profile
            }
        );
    }
    if let Some((first, rest)) = reports.split_first() {
        for c in rest {
            let (a, b) = (&first.report, &c.report);
            let _ = writeln!(
                out,
                "  {} vs {}: D_response {:+.2} cm (T_stereo {:+.1} ms); known range {:+.2} m, detection range {:+.2} m",
                c.label,
                first.label,
                (b.d_response_m - a.d_response_m) * 100.0,
                b.t_stereo_ms - a.t_stereo_ms,
                b.known_range_acuity_m - a.known_range_acuity_m,
                b.y_max_acuity_m - a.y_max_acuity_m
            );
        }
    }
    out
}
