//! The network latency plot of `parallax bench net --plot` (the paper's Figure 4 style):
//! log-log one-way latency against message size, one line per transport, and the link's
//! 100 % line when its rate is known.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::full_palette::GREY_500;

use crate::figure::{drawn_atomically, register_font, CHART, FONT_FAMILY, TRANSPORT_COLOURS};
use crate::LabError;

/// The y label area of this plot is wider than [`CHART`]'s (latencies in µs need the room).
const Y_LABEL_AREA_PX: u32 = 72;

/// One transport's measurement: its name and (message bytes, median one-way latency µs).
#[derive(Clone, Debug, PartialEq)]
pub struct LatencySeries {
    pub transport: String,
    pub points: Vec<(usize, f64)>,
}

/// Writes the plot as a PNG at `path`. With `link_mbit` (Mbit/s), adds the line of a link
/// used at 100 %. An error when there are not two sizes with positive latencies.
pub fn write_net_plot(
    path: &Path,
    title: &str,
    runs: &[LatencySeries],
    link_mbit: Option<f64>,
) -> Result<(), LabError> {
    drawn_atomically(path, |file| {
        draw_net_plot(file, path, title, runs, link_mbit)
    })
}

/// [`write_net_plot`] drawn into `file` (errors name `path`).
fn draw_net_plot(
    file: &Path,
    path: &Path,
    title: &str,
    runs: &[LatencySeries],
    link_mbit: Option<f64>,
) -> Result<(), LabError> {
    register_font()?;
    let points = |r: &LatencySeries| {
        r.points
            .iter()
            .map(|&(bytes, median_us)| (bytes as f64, median_us))
            .collect::<Vec<_>>()
    };
    let all: Vec<(f64, f64)> = runs.iter().flat_map(points).collect();
    let x0 = all.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let x1 = all.iter().map(|p| p.0).fold(0.0, f64::max);
    let mut y0 = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let mut y1 = all.iter().map(|p| p.1).fold(0.0, f64::max);
    if let Some(m) = link_mbit {
        y0 = y0.min(x0 * 8.0 / m);
        y1 = y1.max(x1 * 8.0 / m);
    }
    if !(x0 > 0.0 && x1 > x0 && y0 > 0.0 && y1 > y0) {
        return Err(LabError::FigureData(
            "need at least two sizes with positive latencies",
        ));
    }
    let err = |e| LabError::draw(path, e);
    let root = BitMapBackend::new(file, CHART.size_px).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_FAMILY, CHART.caption_px))
        .margin(CHART.margin_px)
        .x_label_area_size(CHART.x_label_area_px)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 1.5..y1 * 1.5).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("message size (bytes)")
        .y_desc("one-way latency (µs)")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style((FONT_FAMILY, CHART.label_px))
        .draw()
        .map_err(err)?;
    for (i, r) in runs.iter().enumerate() {
        let c = TRANSPORT_COLOURS[i % TRANSPORT_COLOURS.len()];
        let p = points(r);
        chart
            .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{} (median)", r.transport))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(p.into_iter().map(|xy| Circle::new(xy, 4, c.filled())))
            .map_err(err)?;
    }
    if let Some(m) = link_mbit {
        chart
            .draw_series(LineSeries::new(
                vec![(x0, x0 * 8.0 / m), (x1, x1 * 8.0 / m)],
                GREY_500.stroke_width(1),
            ))
            .map_err(err)?
            .label(format!("{m} Mbit/s at 100 %"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], GREY_500.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, CHART.legend_px))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_size_is_an_error_and_two_make_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("net.png");
        let one = [LatencySeries {
            transport: "tcp".into(),
            points: vec![(64, 20.0)],
        }];
        let err = write_net_plot(&path, "t", &one, None).unwrap_err();
        assert!(err.to_string().contains("two sizes"), "{err}");
        let two = [LatencySeries {
            transport: "tcp".into(),
            points: vec![(64, 20.0), (65536, 300.0)],
        }];
        write_net_plot(&path, "t", &two, Some(1000.0)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}
