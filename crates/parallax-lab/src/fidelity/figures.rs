//! Figures of the study: the paper's Figures 9-10 (terrain maps side by side per size
//! and cell, beside the truth, with the rocks outlined) and recall against range per
//! resolution. PNG via `plotters`; the font and the recall chart's style are
//! [`crate::figure`]'s.

use std::path::Path;

use parallax_image::{save_rgb_png, RgbImage};
use parallax_scene::Rock;
use parallax_terrain::{render_top_down, RenderOptions, TerrainMap};
use plotters::prelude::*;

use super::{FidelityResult, SceneMaps, OBSTACLE_HEIGHT_M};
use crate::figure::{drawn_atomically, register_font, COMPACT_CHART, FONT_FAMILY, SIZE_COLOURS};
use crate::LabError;

/// Map panels are drawn at up to this many pixels per metre, and at most this wide.
const PX_PER_M: f64 = 24.0;
const MAX_PANEL_PX: f64 = 260.0;
/// Column and row labels of the map figure, and its title.
const LABEL_PX: u32 = 22;
const TITLE_PX: u32 = 18;
const MARGIN_PX: usize = 8;
const HEADER_PX: usize = 28;
const ROW_LABEL_PX: usize = 70;
/// The legend lines under the map figure.
const FOOTER_PX: u32 = 14;
const FOOTER_LINE_PX: usize = 18;

/// What the map figure's marks mean, and what made its maps.
fn legend_lines(source: &str, reference: &str, rocks: bool) -> Vec<String> {
    let truth = if reference == "heightGT" {
        "the map of the scene's height ground truth (heightGT)"
    } else {
        "the map of the full-resolution ground-truth disparity"
    };
    let mut lines = vec![
        format!("Columns: 'truth' = {truth};"),
        format!("the others = maps from {source} at that image size. Rows: cell size."),
        "Classes: green safe, yellow somewhat safe, red unsafe, grey unknown. Arcs: range rings every 1 m; bar: 1 m.".to_string(),
    ];
    if rocks {
        lines.push(format!(
            "Black circles: rocks >= {:.0} cm (h_obs, the ones recall counts); blue circles: smaller rocks.",
            OBSTACLE_HEIGHT_M * 100.0
        ));
    }
    lines
}

fn plot_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> LabError {
    LabError::draw(path, e)
}

fn panel(map: &TerrainMap, rocks: Option<&[Rock]>) -> RgbImage {
    let g = map.geometry();
    let width_m = g.cols as f64 * f64::from(g.cell_m);
    let px_per_m = PX_PER_M.min(MAX_PANEL_PX / width_m.max(1e-3));
    let k = ((px_per_m * f64::from(g.cell_m)).round() as usize).max(1);
    let mut img = render_top_down(
        map,
        &RenderOptions {
            px_per_cell: k,
            ..RenderOptions::default()
        },
    );
    let m_per_px = f64::from(g.cell_m) / k as f64;
    let y_top = f64::from(g.y_max_m());
    if let Some(rocks) = rocks {
        for r in rocks {
            let (cx, cy) = (
                (r.x_m - f64::from(g.x_min_m)) / m_per_px,
                (y_top - r.y_m) / m_per_px,
            );
            let rad = r.radius_m / m_per_px;
            let steps = (rad * 8.0).max(24.0) as usize;
            let colour = if r.height_m >= OBSTACLE_HEIGHT_M {
                [0, 0, 0]
            } else {
                [90, 90, 255]
            };
            for s in 0..steps {
                let a = s as f64 / steps as f64 * std::f64::consts::TAU;
                let (x, y) = (cx + rad * a.cos(), cy + rad * a.sin());
                if x >= 0.0 && y >= 0.0 {
                    img.put(x as usize, y as usize, colour);
                }
            }
        }
    }
    img
}

fn blit(dst: &mut RgbImage, src: &RgbImage, x0: usize, y0: usize) {
    for y in 0..src.height {
        for x in 0..src.width {
            dst.put(x0 + x, y0 + y, src.get(x, y));
        }
    }
}

/// Figures 9-10 for one scene: a column per image size (and the truth), a row per
/// cell size. Rocks ≥ h_obs are outlined black, smaller ones blue.
pub fn write_scene_maps(maps: &SceneMaps, path: &Path) -> Result<(), LabError> {
    register_font()?;
    let mut sizes: Vec<String> = Vec::new();
    for (s, _, _) in &maps.measured {
        if !sizes.contains(s) {
            sizes.push(s.clone());
        }
    }
    let rocks = maps.rocks.as_deref();
    let mut rows: Vec<Vec<(String, RgbImage)>> = Vec::new();
    for (cell, truth) in &maps.truth {
        let mut row = vec![("truth".to_string(), panel(truth, rocks))];
        for s in &sizes {
            if let Some((_, _, m)) = maps
                .measured
                .iter()
                .find(|(ms, c, _)| ms == s && (c - cell).abs() < 1e-9)
            {
                row.push((s.clone(), panel(m, rocks)));
            }
        }
        rows.push(row);
    }
    let pw = rows
        .iter()
        .flatten()
        .map(|(_, p)| p.width)
        .max()
        .unwrap_or(1);
    let ph = rows
        .iter()
        .flatten()
        .map(|(_, p)| p.height)
        .max()
        .unwrap_or(1);
    let ncols = rows.iter().map(Vec::len).max().unwrap_or(1);
    let w = ROW_LABEL_PX + ncols * (pw + MARGIN_PX);
    let legend = legend_lines(&maps.source, &maps.reference, maps.rocks.is_some());
    let h = HEADER_PX * 2 + rows.len() * (ph + MARGIN_PX) + legend.len() * FOOTER_LINE_PX;
    let mut canvas = RgbImage::new(w, h, [255, 255, 255]);
    for (ri, row) in rows.iter().enumerate() {
        for (ci, (_, p)) in row.iter().enumerate() {
            blit(
                &mut canvas,
                p,
                ROW_LABEL_PX + ci * (pw + MARGIN_PX),
                HEADER_PX * 2 + ri * (ph + MARGIN_PX),
            );
        }
    }
    {
        let root =
            BitMapBackend::with_buffer(&mut canvas.data, (w as u32, h as u32)).into_drawing_area();
        let style = (FONT_FAMILY, LABEL_PX).into_font().color(&BLACK);
        let title = format!(
            "{}: terrain maps (green safe, yellow somewhat safe, red unsafe, grey unknown)",
            maps.scene
        );
        root.draw_text(
            &title,
            &(FONT_FAMILY, TITLE_PX).into_font().color(&BLACK),
            (MARGIN_PX as i32, 4),
        )
        .map_err(|e| plot_err(path, e))?;
        if let Some(first) = rows.first() {
            for (ci, (label, _)) in first.iter().enumerate() {
                let x = (ROW_LABEL_PX + ci * (pw + MARGIN_PX)) as i32;
                root.draw_text(label, &style, (x, HEADER_PX as i32))
                    .map_err(|e| plot_err(path, e))?;
            }
        }
        let footer_top = HEADER_PX * 2 + rows.len() * (ph + MARGIN_PX);
        let small = (FONT_FAMILY, FOOTER_PX).into_font().color(&BLACK);
        for (li, line) in legend.iter().enumerate() {
            let y = (footer_top + li * FOOTER_LINE_PX) as i32;
            root.draw_text(line, &small, (MARGIN_PX as i32, y))
                .map_err(|e| plot_err(path, e))?;
        }
        for (ri, (cell, _)) in maps.truth.iter().enumerate() {
            let y = (HEADER_PX * 2 + ri * (ph + MARGIN_PX) + ph / 2) as i32;
            root.draw_text(&format!("{:.1} cm", cell * 100.0), &style, (4, y))
                .map_err(|e| plot_err(path, e))?;
        }
        root.present().map_err(|e| plot_err(path, e))?;
    }
    save_rgb_png(path, &canvas)?;
    Ok(())
}

/// Recall against range (rocks ≥ h_obs pooled over all scenes, 1 m bins) per image
/// size, one figure per cell size.
/// `source` says what made the maps (see [`super::FidelityConfig::source_label`]).
pub fn write_recall_plot(
    results: &[FidelityResult],
    cell_m: f64,
    source: &str,
    path: &Path,
) -> Result<(), LabError> {
    drawn_atomically(path, |file| {
        draw_recall_plot(results, cell_m, source, file, path)
    })
}

/// [`write_recall_plot`] drawn into `file` (errors name `path`).
fn draw_recall_plot(
    results: &[FidelityResult],
    cell_m: f64,
    source: &str,
    file: &Path,
    path: &Path,
) -> Result<(), LabError> {
    register_font()?;
    let style = COMPACT_CHART;
    let mut sizes: Vec<(usize, String)> = Vec::new();
    for r in results.iter().filter(|r| (r.cell_m - cell_m).abs() < 1e-9) {
        if !sizes.iter().any(|(_, s)| s == &r.size) {
            sizes.push((r.width, r.size.clone()));
        }
    }
    sizes.sort_by_key(|s| std::cmp::Reverse(s.0));
    let x_max = results
        .iter()
        .flat_map(|r| r.score.by_range.iter())
        .filter(|b| b.eligible > 0)
        .map(|b| b.y_to_m)
        .fold(1.0f64, f64::max);
    let root = BitMapBackend::new(file, style.size_px).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Obstacle recall vs range, {:.1} cm cells: maps from {source}",
                cell_m * 100.0
            ),
            (FONT_FAMILY, style.caption_px),
        )
        .margin(style.margin_px)
        .x_label_area_size(style.x_label_area_px)
        .y_label_area_size(style.y_label_area_px)
        .build_cartesian_2d(0.0..x_max, 0.0..1.05)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("ground range y (m)")
        .y_desc("recall (rocks >= 20 cm)")
        .label_style((FONT_FAMILY, style.label_px))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let palette = SIZE_COLOURS;
    for (i, (_, size)) in sizes.iter().enumerate() {
        let colour = palette[i % palette.len()];
        let mut pooled: Vec<(f64, usize, usize)> = Vec::new();
        for r in results
            .iter()
            .filter(|r| &r.size == size && (r.cell_m - cell_m).abs() < 1e-9)
        {
            for (k, b) in r.score.by_range.iter().enumerate() {
                if pooled.len() <= k {
                    pooled.push(((b.y_from_m + b.y_to_m) / 2.0, 0, 0));
                }
                pooled[k].1 += b.eligible;
                pooled[k].2 += b.detected;
            }
        }
        let pts: Vec<(f64, f64)> = pooled
            .iter()
            .filter(|p| p.1 > 0)
            .map(|p| (p.0, p.2 as f64 / p.1 as f64))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(size.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(|e| plot_err(path, e))?;
        // Eq. 12's predicted detection range for this size, as a dashed vertical line.
        if let Some(r) = results.iter().find(|r| &r.size == size) {
            let x = r.predicted_detection_range_m.min(x_max);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x, 0.0), (x, 1.05)],
                    6,
                    4,
                    colour.stroke_width(1),
                ))
                .map_err(|e| plot_err(path, e))?;
        }
    }
    // Legend entries for the marks shared by every size (empty series: a label only).
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(|e| plot_err(path, e))?
        .label("dots: pooled recall in 1 m bins")
        .legend(|(x, y)| Circle::new((x + 9, y), 3, BLACK.filled()));
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(|e| plot_err(path, e))?
        .label("dashed: eq. 12 predicted detection range")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (5, 0)], BLACK.stroke_width(1))
                + PathElement::new(vec![(9, 0), (14, 0)], BLACK.stroke_width(1))
        });
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, style.legend_px))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
