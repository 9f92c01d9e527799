//! The figure of `parallax calibrate --plot`: for each camera, every detected corner at its
//! place in the image (its coverage), coloured by its reprojection error, with the residual
//! drawn as a line magnified by a stated factor.

use std::path::Path;

use plotters::prelude::*;

use crate::figure::{drawn_atomically, register_font, FONT_FAMILY};
use crate::LabError;

/// How much the residual lines are magnified.
pub const RESIDUAL_SCALE: f64 = 50.0;

/// One camera's corners: `(position px, residual px)`.
pub type CornerResiduals = Vec<([f64; 2], [f64; 2])>;

/// Writes the two panels (left, right) as a PNG; `title` names what made it.
pub fn write_calib_plot(
    path: &Path,
    title: &str,
    width: usize,
    height: usize,
    cameras: [&CornerResiduals; 2],
) -> Result<(), LabError> {
    if width == 0 || height == 0 {
        return Err(LabError::FigureData("image size is zero"));
    }
    drawn_atomically(path, |file| {
        register_font()?;
        let err = |e| LabError::draw(path, e);
        let panel_w = 560u32;
        let panel_h = (panel_w as f64 * height as f64 / width as f64).round() as u32 + 60;
        let root = BitMapBackend::new(file, (2 * panel_w, panel_h + 50)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, (FONT_FAMILY, 20)).map_err(err)?;
        let panels = root.split_evenly((1, 2));
        let max_err = cameras
            .iter()
            .flat_map(|c| c.iter())
            .map(|(_, r)| r[0].hypot(r[1]))
            .fold(1e-9, f64::max);
        for (panel, (name, corners)) in panels.iter().zip(["left", "right"].iter().zip(cameras)) {
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{name}: {} corners, colour = error (max {max_err:.2} px), lines x{RESIDUAL_SCALE}",
                        corners.len()
                    ),
                    (FONT_FAMILY, 13),
                )
                .margin(8)
                .x_label_area_size(24)
                .y_label_area_size(36)
                .build_cartesian_2d(0.0..width as f64, height as f64..0.0)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .label_style((FONT_FAMILY, 11))
                .draw()
                .map_err(err)?;
            let colour = |e: f64| {
                let t = (e / max_err).clamp(0.0, 1.0);
                RGBColor(
                    (40.0 + 215.0 * t) as u8,
                    (160.0 * (1.0 - t)) as u8,
                    (220.0 * (1.0 - t)) as u8,
                )
            };
            chart
                .draw_series(corners.iter().map(|(p, r)| {
                    PathElement::new(
                        vec![
                            (p[0], p[1]),
                            (p[0] + RESIDUAL_SCALE * r[0], p[1] + RESIDUAL_SCALE * r[1]),
                        ],
                        colour(r[0].hypot(r[1])).stroke_width(1),
                    )
                }))
                .map_err(err)?;
            chart
                .draw_series(
                    corners.iter().map(|(p, r)| {
                        Circle::new((p[0], p[1]), 2, colour(r[0].hypot(r[1])).filled())
                    }),
                )
                .map_err(err)?;
        }
        root.present().map_err(err)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_is_written_and_a_zero_size_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.png");
        let c: CornerResiduals = vec![([10.0, 20.0], [0.1, -0.2]), ([100.0, 50.0], [0.0, 0.3])];
        assert!(write_calib_plot(&path, "t", 0, 10, [&c, &c]).is_err());
        write_calib_plot(&path, "t", 640, 480, [&c, &c]).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
}
