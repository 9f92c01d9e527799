//! Plots of `parallax sweep --plot DIR` (PNG and SVG, drawn with `plotters`): the paper's
//! Figure 6 (y_max against the height to resolve, per resolution), Figure 7 (D_response against
//! clock, per resolution) and power against D_response with the Pareto front. The numbers are
//! `parallax_design`'s equations; the font and style are [`crate::figure`]'s.

use std::path::{Path, PathBuf};

use parallax_design::equations as eq;
use parallax_design::sweep::{SweepResult, DEFAULT_COLUMNS};
use parallax_design::{evaluate, Robot};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::full_palette::{BLUE_700, GREY_400, ORANGE_700, RED_700};

use crate::figure::{drawn_atomically, register_font, CHART, FONT_FAMILY, SERIES_COLOURS};
use crate::LabError;

/// Size of every plot (px).
pub const PLOT_SIZE_PX: (u32, u32) = CHART.size_px;
/// Heights to resolve plotted in Figure 6 (m): from, to, step.
const FIG6_H_M: (f64, f64, f64) = (0.02, 0.30, 0.005);
/// Clock range of Figure 7 (MHz): from, to, step (the span of the paper's Figure 5).
const FIG7_CLOCK_MHZ: (f64, f64, f64) = (100.0, 1400.0, 10.0);
const CM_PER_M: f64 = 100.0;
/// Tick labels wanted on a logarithmic axis (few: only the decades get labels).
const LOG_AXIS_LABELS: usize = 4;
/// Tick labels wanted on a linear axis.
const LINEAR_AXIS_LABELS: usize = 10;

/// One polyline of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// The data and labels of one chart.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Caption.
    pub title: String,
    /// x axis description.
    pub x_label: String,
    /// y axis description.
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Series>,
    /// Point sets (drawn as dots).
    pub scatter: Vec<Series>,
    /// Points to ring (open circles over the dots), with the legend saying why.
    pub rings: Vec<Series>,
    /// Horizontal reference lines (label, y).
    pub hlines: Vec<(String, f64)>,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// Legend in the upper right corner (else upper left).
    pub legend_right: bool,
}

fn steps(from: f64, to: f64, step: f64) -> impl Iterator<Item = f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(move |i| from + step * i as f64)
}

/// Figure 6: eq. 12's y_max against the height to resolve h, for 80/160/320/640 columns, with
/// the robot's field of view, baseline and sub-pixel step, and eq. 13's requirement.
pub fn figure6(robot: &Robot) -> Chart {
    let cam = &robot.camera;
    let report = evaluate(robot);
    let lines = DEFAULT_COLUMNS
        .iter()
        .map(|&columns| Series {
            label: format!("{columns}x{}", eq::rows_for_columns(columns)),
            points: steps(FIG6_H_M.0, FIG6_H_M.1, FIG6_H_M.2)
                .map(|h_m| {
                    let d_m = eq::detection_range_m(
                        h_m,
                        cam.baseline_m,
                        columns,
                        report.fov_deg,
                        cam.disparity_step_px(),
                    );
                    (h_m, eq::ground_range_m(d_m, cam.height_m))
                })
                .collect(),
        })
        .collect();
    Chart {
        title: format!(
            "Fig. 6: y_max vs height resolved (b = {} m, 1/{} px, fov {:.1} deg)",
            cam.baseline_m, cam.subpixel, report.fov_deg
        ),
        x_label: "height to resolve h = h_obs / 2 [m]".to_string(),
        y_label: "y_max (eq. 12) [m]".to_string(),
        lines,
        scatter: Vec::new(),
        rings: Vec::new(),
        hlines: vec![(
            format!("eq. 13 requirement {:.2} m", report.y_max_required_m),
            report.y_max_required_m,
        )],
        x_log: false,
        y_log: false,
        legend_right: false,
    }
}

/// Figure 7: eq. 6/18's D_response against CPU clock for 80/160/320/640 columns, with the
/// robot's α, β, T_network, CPU count and terrain factor.
pub fn figure7(robot: &Robot) -> Chart {
    let lines = DEFAULT_COLUMNS
        .iter()
        .map(|&columns| {
            let mut r = robot.clone();
            r.camera.columns = columns;
            r.camera.rows = eq::rows_for_columns(columns);
            Series {
                label: format!("{columns}x{}", r.camera.rows),
                points: steps(FIG7_CLOCK_MHZ.0, FIG7_CLOCK_MHZ.1, FIG7_CLOCK_MHZ.2)
                    .map(|mhz| {
                        r.compute.clock_mhz = mhz;
                        (mhz, evaluate(&r).d_response_m * CM_PER_M)
                    })
                    .collect(),
            }
        })
        .collect();
    Chart {
        title: format!(
            "Fig. 7: D_response vs clock (v = {} m/s, {} CPU, terrain x{})",
            robot.robot.velocity_m_s, robot.compute.cpus, robot.compute.terrain_factor
        ),
        x_label: "CPU clock [MHz]".to_string(),
        y_label: "D_response (eq. 6) [cm]".to_string(),
        lines,
        scatter: Vec::new(),
        rings: Vec::new(),
        hlines: vec![("3 cm (paper)".to_string(), 3.0)],
        x_log: false,
        y_log: true,
        legend_right: true,
    }
}

/// Power against D_response of every swept configuration, with the Pareto front.
pub fn power_vs_response(sweep: &SweepResult) -> Chart {
    let pick = |feasible: bool| Series {
        label: if feasible { "feasible" } else { "infeasible" }.to_string(),
        points: sweep
            .configurations
            .iter()
            .filter(|p| p.feasible == feasible)
            .map(|p| (p.d_response_m * CM_PER_M, p.power_w))
            .collect(),
    };
    Chart {
        title: "Computing power vs response distance (sweep)".to_string(),
        x_label: "D_response [cm]".to_string(),
        y_label: "P_computing (eq. 14) [W]".to_string(),
        lines: vec![Series {
            label: "Pareto front".to_string(),
            points: sweep
                .pareto_front
                .iter()
                .map(|p| (p.d_response_m * CM_PER_M, p.power_w))
                .collect(),
        }],
        scatter: vec![pick(false), pick(true)],
        // the catalog's unmeasured CPUs: their α/β (so time and power) are assumptions
        rings: vec![Series {
            label: "ringed: CPU alpha/beta assumed, not measured".to_string(),
            points: sweep
                .configurations
                .iter()
                .filter(|p| p.assumed)
                .map(|p| (p.d_response_m * CM_PER_M, p.power_w))
                .collect(),
        }],
        hlines: Vec::new(),
        x_log: true,
        y_log: true,
        legend_right: false,
    }
}

/// A tick label: at most 3 decimals, trailing zeros dropped.
fn tick(value: &f64) -> String {
    let text = format!("{value:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// (min, max) of all values of a chart along one axis, padded; positive for log axes.
fn extent(chart: &Chart, y: bool, log: bool) -> (f64, f64) {
    let mut values: Vec<f64> = chart
        .lines
        .iter()
        .chain(chart.scatter.iter())
        .flat_map(|s| s.points.iter().map(move |p| if y { p.1 } else { p.0 }))
        .collect();
    if y {
        values.extend(chart.hlines.iter().map(|h| h.1));
    }
    values.retain(|v| v.is_finite() && (!log || *v > 0.0));
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return (1.0, 10.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-9);
        (
            (lo - pad)
                .min(0.0)
                .max(if lo >= 0.0 { 0.0 } else { lo - pad }),
            hi + pad,
        )
    }
}

/// The backend's error, boxed (its text already says all there is: it has no source).
type DrawError = Box<dyn std::error::Error + Send + Sync>;

fn draw<DB, X, Y>(root: &DrawingArea<DB, Shift>, chart: &Chart, x: X, y: Y) -> Result<(), DrawError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| DrawError::from(err);
    root.fill(&WHITE).map_err(e)?;
    let mut ctx = ChartBuilder::on(root)
        .caption(&chart.title, (FONT_FAMILY, CHART.caption_px))
        .margin(CHART.margin_px)
        .x_label_area_size(CHART.x_label_area_px)
        .y_label_area_size(CHART.y_label_area_px)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    let labels = |log: bool| {
        if log {
            LOG_AXIS_LABELS
        } else {
            LINEAR_AXIS_LABELS
        }
    };
    ctx.configure_mesh()
        .x_labels(labels(chart.x_log))
        .y_labels(labels(chart.y_log))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((FONT_FAMILY, CHART.label_px))
        .axis_desc_style((FONT_FAMILY, CHART.axis_desc_px))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(e)?;
    for (i, series) in chart.scatter.iter().enumerate() {
        let colour = if i == 0 && chart.scatter.len() > 1 {
            GREY_400
        } else {
            BLUE_700
        };
        ctx.draw_series(
            series
                .points
                .iter()
                .map(|&p| Circle::new(p, 3, colour.filled())),
        )
        .map_err(e)?
        .label(series.label.clone())
        .legend(move |(px, py)| Circle::new((px + 10, py), 4, colour.filled()));
    }
    for series in chart.rings.iter().filter(|s| !s.points.is_empty()) {
        let style = ORANGE_700.stroke_width(2);
        ctx.draw_series(series.points.iter().map(|&p| Circle::new(p, 6, style)))
            .map_err(e)?
            .label(series.label.clone())
            .legend(move |(px, py)| Circle::new((px + 10, py), 6, style));
    }
    let (x_lo, x_hi) = extent(chart, false, chart.x_log);
    for (label, level) in &chart.hlines {
        let style = BLACK.mix(0.6).stroke_width(1);
        ctx.draw_series(LineSeries::new([(x_lo, *level), (x_hi, *level)], style))
            .map_err(e)?
            .label(label.clone())
            .legend(move |(px, py)| PathElement::new([(px, py), (px + 20, py)], style));
    }
    for (i, series) in chart.lines.iter().enumerate() {
        let colour = if chart.scatter.is_empty() {
            SERIES_COLOURS[i % SERIES_COLOURS.len()]
        } else {
            RED_700
        };
        let style = colour.stroke_width(2);
        ctx.draw_series(LineSeries::new(series.points.iter().copied(), style))
            .map_err(e)?
            .label(series.label.clone())
            .legend(move |(px, py)| PathElement::new([(px, py), (px + 20, py)], style));
        if !chart.scatter.is_empty() {
            ctx.draw_series(
                series
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, 5, colour.stroke_width(2))),
            )
            .map_err(e)?;
        }
    }
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, CHART.legend_px))
        .position(if chart.legend_right {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::UpperLeft
        })
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

fn draw_any<DB>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), DrawError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (x0, x1) = extent(chart, false, chart.x_log);
    let (y0, y1) = extent(chart, true, chart.y_log);
    match (chart.x_log, chart.y_log) {
        (false, false) => draw(root, chart, x0..x1, y0..y1),
        (false, true) => draw(root, chart, x0..x1, (y0..y1).log_scale()),
        (true, false) => draw(root, chart, (x0..x1).log_scale(), y0..y1),
        (true, true) => draw(root, chart, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

/// Writes `chart` as `DIR/NAME.png` and `DIR/NAME.svg`; returns both paths.
pub fn write_chart(chart: &Chart, dir: &Path, name: &str) -> Result<Vec<PathBuf>, LabError> {
    register_font()?;
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    let plot_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source: DrawError| LabError::Draw { path, source }
    };
    drawn_atomically(&png, |tmp| {
        draw_any(
            &BitMapBackend::new(tmp, PLOT_SIZE_PX).into_drawing_area(),
            chart,
        )
        .map_err(plot_err(&png))
    })?;
    drawn_atomically(&svg, |tmp| {
        draw_any(
            &SVGBackend::new(tmp, PLOT_SIZE_PX).into_drawing_area(),
            chart,
        )
        .map_err(plot_err(&svg))
    })?;
    Ok(vec![png, svg])
}

/// Writes Figure 6, Figure 7 and (with a sweep) power vs D_response into `dir` (created if
/// needed); returns the files written.
pub fn write_plots(
    robot: &Robot,
    sweep: Option<&SweepResult>,
    dir: &Path,
) -> Result<Vec<PathBuf>, LabError> {
    std::fs::create_dir_all(dir).map_err(|source| LabError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files = write_chart(&figure6(robot), dir, "fig6_ymax_vs_h")?;
    files.extend(write_chart(
        &figure7(robot),
        dir,
        "fig7_dresponse_vs_clock",
    )?);
    if let Some(sweep) = sweep {
        files.extend(write_chart(
            &power_vs_response(sweep),
            dir,
            "power_vs_dresponse",
        )?);
    }
    Ok(files)
}
