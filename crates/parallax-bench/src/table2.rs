//! The paper's Table 2 layout: one row per clock and size, a cycles line then a ms line
//! for each stage and T_stereo, here followed by median and max lines, terrain and the
//! measured terrain factor.

use crate::{
    BenchReport, ImageSize, STAGE_DISPARITY, STAGE_POINT_CLOUD, STAGE_RECTIFY, STAGE_STEREO,
    STAGE_TERRAIN,
};

/// Picks one statistic (min, median or max ms) of a result.
type Statistic = fn(&crate::StageResult) -> f64;

const LABEL_WIDTH: usize = 20;
const CELL_WIDTH: usize = 18;

/// Column heads: the paper's method names for the engine stages.
const COLUMNS: [(&str, &str); 5] = [
    (STAGE_RECTIFY, "preProcessImages"),
    (STAGE_DISPARITY, "generateDisparity"),
    (STAGE_POINT_CLOUD, "generatePtCloud"),
    (STAGE_STEREO, "T_stereo"),
    (STAGE_TERRAIN, "terrain"),
];

/// Thousands-separated integer (`54,568,427`).
pub fn group_thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

fn ms_text(ms: f64) -> String {
    if ms >= 100.0 {
        format!("{ms:.1} ms")
    } else if ms >= 1.0 {
        format!("{ms:.2} ms")
    } else {
        format!("{ms:.3} ms")
    }
}

fn clock_label(report: &BenchReport) -> String {
    let m = &report.machine;
    match (m.clock_period_ns(), m.clock_mhz) {
        (Some(p), Some(mhz)) => format!("{p:.3} ns ({mhz:.0} MHz)"),
        (Some(p), None) => format!("{p:.3} ns"),
        _ => "clock unknown".to_string(),
    }
}

/// Renders one or more reports (e.g. one per clock speed) in the Table 2 layout.
pub fn render(reports: &[&BenchReport]) -> String {
    let has = |stage: &str| {
        reports
            .iter()
            .any(|r| r.stages().iter().any(|s| s == stage))
    };
    let with_terrain = has(STAGE_TERRAIN);
    let columns: Vec<(&str, &str)> = COLUMNS
        .iter()
        .copied()
        .filter(|(s, _)| *s != STAGE_TERRAIN || with_terrain)
        .collect();
    let mut out = String::new();
    out.push_str(&format!("{:<LABEL_WIDTH$}", "T_cpuclk / size"));
    for (_, head) in &columns {
        out.push_str(&format!("{head:>CELL_WIDTH$}"));
    }
    if with_terrain {
        out.push_str(&format!("{:>CELL_WIDTH$}", "terrain factor"));
    }
    out.push('\n');
    for report in reports {
        for size in report.sizes() {
            push_row(&mut out, report, size, &columns, with_terrain);
        }
    }
    out
}

fn push_row(
    out: &mut String,
    report: &BenchReport,
    size: ImageSize,
    columns: &[(&str, &str)],
    with_terrain: bool,
) {
    let cell = |stage: &str, f: Statistic| -> String {
        if stage == STAGE_STEREO {
            let parts: Vec<f64> = [STAGE_RECTIFY, STAGE_DISPARITY, STAGE_POINT_CLOUD]
                .iter()
                .filter_map(|s| report.get(size, s).map(f))
                .collect();
            return if parts.is_empty() {
                "-".into()
            } else {
                ms_text(parts.iter().sum())
            };
        }
        report
            .get(size, stage)
            .map_or("-".into(), |r| ms_text(f(r)))
    };
    let lines: [(String, Statistic); 3] = [
        (format!("{size}  min"), |r| r.min_ms),
        ("  median".to_string(), |r| r.median_ms),
        ("  max".to_string(), |r| r.max_ms),
    ];
    // The paper's cycles line first.
    out.push_str(&format!("{:<LABEL_WIDTH$}", clock_label(report)));
    for (stage, _) in columns {
        let text = report
            .min_cycles(size, stage)
            .map_or("-".to_string(), |c| format!("{} cyc", group_thousands(c)));
        out.push_str(&format!("{text:>CELL_WIDTH$}"));
    }
    out.push('\n');
    for (i, (label, f)) in lines.iter().enumerate() {
        out.push_str(&format!("{label:<LABEL_WIDTH$}"));
        for (stage, _) in columns {
            out.push_str(&format!("{:>CELL_WIDTH$}", cell(stage, *f)));
        }
        if with_terrain && i == 0 {
            let factor = match (
                report.min_ms(size, STAGE_STEREO),
                report.min_ms(size, STAGE_TERRAIN),
            ) {
                (Some(s), Some(t)) if s > 0.0 => format!("{:.3}", (s + t) / s),
                _ => "-".into(),
            };
            out.push_str(&format!("{factor:>CELL_WIDTH$}"));
        }
        out.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands() {
        assert_eq!(group_thousands(0), "0");
        assert_eq!(group_thousands(999), "999");
        assert_eq!(group_thousands(1000), "1,000");
        assert_eq!(group_thousands(54_568_427), "54,568,427");
    }
}
