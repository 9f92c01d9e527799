//! What every figure of Parallax shares: the embedded font, its registration, the chart
//! styles (sizes, margins, text sizes) and the colours.
//!
//! Text uses DejaVu Sans (embedded by `parallax_image::text`, Bitstream Vera licence, see
//! `crates/parallax-image/assets/LICENSE-DejaVu.txt`), registered once as the [`FONT_FAMILY`] family,
//! so a figure's pixels do not depend on the fonts of the machine that draws it.

use std::sync::OnceLock;

use plotters::style::full_palette::{BLUE_700, GREEN_700, ORANGE_700, PURPLE_700, RED_700};
use plotters::style::{FontStyle, RGBColor};

use crate::LabError;

/// The embedded font (DejaVu Sans).
pub use parallax_image::text::FONT_TTF;
/// The family every figure names; [`register_font`] maps it to [`FONT_TTF`].
pub const FONT_FAMILY: &str = "sans-serif";

/// Sizes of one kind of chart, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChartStyle {
    /// Width × height of the whole figure.
    pub size_px: (u32, u32),
    /// Margin around the chart.
    pub margin_px: u32,
    /// Caption text.
    pub caption_px: u32,
    /// Tick labels.
    pub label_px: u32,
    /// Axis descriptions.
    pub axis_desc_px: u32,
    /// Legend text.
    pub legend_px: u32,
    /// Height of the x label area and width of the y label area.
    pub x_label_area_px: u32,
    pub y_label_area_px: u32,
}

/// The full-size chart: the design plots (`parallax sweep --plot`) and, with a wider y label
/// area, the network latency plot.
pub const CHART: ChartStyle = ChartStyle {
    size_px: (900, 600),
    margin_px: 16,
    caption_px: 22,
    label_px: 15,
    axis_desc_px: 17,
    legend_px: 15,
    x_label_area_px: 48,
    y_label_area_px: 64,
};

/// The compact chart of the terrain-fidelity study (recall against range).
pub const COMPACT_CHART: ChartStyle = ChartStyle {
    size_px: (640, 420),
    margin_px: 12,
    caption_px: 20,
    label_px: 14,
    axis_desc_px: 14,
    legend_px: 14,
    x_label_area_px: 40,
    y_label_area_px: 50,
};

/// Line colours of the design plots, one per series in turn.
pub const SERIES_COLOURS: [RGBColor; 5] = [BLUE_700, RED_700, GREEN_700, ORANGE_700, PURPLE_700];
/// Line colours of the network latency plot, one per transport in turn.
pub const TRANSPORT_COLOURS: [RGBColor; 3] = [BLUE_700, RED_700, ORANGE_700];
/// Line colours of the fidelity study's recall curves, one per image size in turn.
pub const SIZE_COLOURS: [RGBColor; 4] = [
    RGBColor(0, 90, 200),
    RGBColor(230, 120, 0),
    RGBColor(200, 30, 30),
    RGBColor(40, 150, 60),
];

/// Registers the embedded font as [`FONT_FAMILY`] (once per process; later calls only report).
pub fn register_font() -> Result<(), LabError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(LabError::Font)
    }
}

/// Draws a figure file through a temporary sibling (`draw` gets its path; the backend
/// writes it when dropped at the end of `draw`), renamed over `path` when complete, so a
/// failed figure leaves the old one whole.
pub fn drawn_atomically(
    path: &std::path::Path,
    draw: impl FnOnce(&std::path::Path) -> Result<(), LabError>,
) -> Result<(), LabError> {
    let tmp = parallax_image::atomic::temporary_sibling(path);
    if let Err(e) = draw(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    parallax_image::atomic::commit_temporary(&tmp, path).map_err(|source| LabError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_registers_and_twice_is_fine() {
        assert!(FONT_TTF.len() > 100_000);
        register_font().unwrap();
        register_font().unwrap();
    }
}
