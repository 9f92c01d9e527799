//! Drawing a map as the paper drew it: top-down, robot at the bottom, forward up; green
//! safe, yellow somewhat safe, red unsafe, grey unknown; range rings every metre and a
//! scale bar ([`render_top_down`], marks only); the picture people read adds the rings'
//! ranges, the bar's length and a legend strip with what made the map
//! ([`render_map_picture`], `map.png`); and the classes over the left image
//! ([`overlay_classes`], with [`with_class_legend`] for `overlay.png`).

use parallax_image::text::{draw_text, legend_strip, stack_below, text_size, LegendEntry};
use parallax_image::RgbImage;

use crate::{CellClass, GridGeometry, TerrainError, TerrainMap};

/// Default screen size of one cell.
pub const DEFAULT_PX_PER_CELL: usize = 8;
/// Class colours (RGB).
pub const SAFE_RGB: [u8; 3] = [46, 160, 67];
pub const SOMEWHAT_SAFE_RGB: [u8; 3] = [240, 200, 40];
pub const UNSAFE_RGB: [u8; 3] = [205, 40, 40];
pub const UNKNOWN_RGB: [u8; 3] = [128, 128, 128];
/// Range-ring colour and the weight it is blended with.
const RING_RGB: [u8; 3] = [20, 20, 20];
const RING_ALPHA: f32 = 0.6;
/// Weight of the class colour over the camera image in [`overlay_classes`].
const OVERLAY_ALPHA: f32 = 0.45;

/// The colour of a class.
pub fn class_rgb(class: CellClass) -> [u8; 3] {
    match class {
        CellClass::Safe => SAFE_RGB,
        CellClass::SomewhatSafe => SOMEWHAT_SAFE_RGB,
        CellClass::Unsafe => UNSAFE_RGB,
        CellClass::Unknown => UNKNOWN_RGB,
    }
}

/// Options of [`render_top_down`] and [`render_map_picture`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Pixels per cell side (≥ 1).
    pub px_per_cell: usize,
    /// Range-ring spacing around the robot, m (≤ 0: no rings).
    pub ring_every_m: f32,
    /// Length of the scale bar, m (≤ 0: no bar).
    pub scale_bar_m: f32,
    /// What made the map, the first line of `map.png`'s legend (e.g. "Parallax SGM
    /// disparity of im0.png"); `None`: "Parallax terrain map".
    pub caption: Option<String>,
}

/// Most pixels [`render_top_down`] draws (64 M: 192 MB of RGB).
pub const MAX_RENDER_PIXELS: usize = 64 * 1024 * 1024;

impl RenderOptions {
    /// The `width × height` of the top-down picture of `geometry`; errors when it would
    /// exceed [`MAX_RENDER_PIXELS`], naming the largest usable `px_per_cell`.
    pub fn image_size(&self, geometry: &GridGeometry) -> Result<(usize, usize), TerrainError> {
        let k = self.px_per_cell.max(1);
        let (w, h) = (
            geometry.cols.saturating_mul(k),
            geometry.rows.saturating_mul(k),
        );
        if w.saturating_mul(h) > MAX_RENDER_PIXELS {
            let cells = geometry.cols.saturating_mul(geometry.rows).max(1);
            return Err(TerrainError::ImageTooLarge {
                width: w,
                height: h,
                max: MAX_RENDER_PIXELS,
                max_px_per_cell: (MAX_RENDER_PIXELS / cells).isqrt(),
            });
        }
        Ok((w, h))
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            px_per_cell: DEFAULT_PX_PER_CELL,
            ring_every_m: 1.0,
            scale_bar_m: 1.0,
            caption: None,
        }
    }
}

fn blend(a: [u8; 3], b: [u8; 3], alpha: f32) -> [u8; 3] {
    let mix = |x: u8, y: u8| (f32::from(x) * (1.0 - alpha) + f32::from(y) * alpha).round() as u8;
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

use parallax_image::text::fill_rect;

/// Text size of the picture's labels and legend, px.
const LABEL_PX: f32 = 13.0;
/// Angle from straight ahead (towards the left) at which each ring is labelled.
const RING_LABEL_DEG: f32 = 25.0;

/// The top-down view: `cols·k × rows·k` pixels, row 0 the far edge.
pub fn render_top_down(map: &TerrainMap, options: &RenderOptions) -> RgbImage {
    let g = map.geometry();
    let k = options.px_per_cell.max(1);
    let (w, h) = (g.cols * k, g.rows * k);
    let mut img = RgbImage::new(w, h, UNKNOWN_RGB);
    for py in 0..h {
        for px in 0..w {
            img.put(px, py, class_rgb(map.class(px / k, py / k)));
        }
    }
    let m_per_px = g.cell_m / k as f32;
    // Range rings: pixels whose ground distance from the robot is within half a pixel of
    // a multiple of the spacing.
    if options.ring_every_m > 0.0 {
        let every = options.ring_every_m;
        for py in 0..h {
            let y = g.y_max_m() - (py as f32 + 0.5) * m_per_px;
            for px in 0..w {
                let x = g.x_min_m + (px as f32 + 0.5) * m_per_px;
                let d = (x * x + y * y).sqrt() / every;
                if d.round() >= 1.0 && (d - d.round()).abs() * every <= 0.5 * m_per_px {
                    let c = img.get(px, py);
                    img.put(px, py, blend(c, RING_RGB, RING_ALPHA));
                }
            }
        }
    }
    let to_px = |x_m: f32, y_m: f32| {
        (
            ((x_m - g.x_min_m) / m_per_px).round() as i64,
            ((g.y_max_m() - y_m) / m_per_px).round() as i64,
        )
    };
    // The robot: a white triangle with a black rim at the origin, pointing forward.
    let (ox, oy) = to_px(0.0, 0.0);
    let size = (2 * k) as i64;
    for dy in 0..size {
        let half = dy / 2;
        for dx in -half..=half {
            let rim = dy == size - 1 || dx.abs() == half;
            let rgb = if rim { [0, 0, 0] } else { [255, 255, 255] };
            let (x, y) = (ox + dx, oy - size + dy);
            if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                img.put(x as usize, y as usize, rgb);
            }
        }
    }
    // Scale bar: bottom-left, white with a black rim, ticks at both ends and the middle.
    if options.scale_bar_m > 0.0 {
        let len = (options.scale_bar_m / m_per_px).round() as i64;
        let (x0, y0) = (k as i64, h as i64 - 2 * k as i64);
        let thick = (k as i64 / 2).max(2);
        fill_rect(
            &mut img,
            x0 - 1,
            y0 - 1,
            x0 + len + 2,
            y0 + thick + 1,
            [0, 0, 0],
        );
        fill_rect(&mut img, x0, y0, x0 + len + 1, y0 + thick, [255, 255, 255]);
        for (tx, tall) in [(x0, 2), (x0 + len / 2, 1), (x0 + len, 2)] {
            let th = tall * thick;
            fill_rect(&mut img, tx - 1, y0 - th - 1, tx + 2, y0, [0, 0, 0]);
            fill_rect(&mut img, tx, y0 - th, tx + 1, y0, [255, 255, 255]);
        }
    }
    img
}

/// The class entries of a legend, with the goodness thresholds that define them.
fn class_entries(safe_above: f32, unsafe_below: f32) -> [(String, [u8; 3]); 4] {
    [
        (format!("safe (goodness >= {safe_above})"), SAFE_RGB),
        ("somewhat safe".to_string(), SOMEWHAT_SAFE_RGB),
        (format!("unsafe (goodness < {unsafe_below})"), UNSAFE_RGB),
        (
            "unknown (too few points, or undecided)".to_string(),
            UNKNOWN_RGB,
        ),
    ]
}

/// `map.png`: [`render_top_down`] with each range ring's distance written on it (m from
/// the camera's ground point), the scale bar's length beside it, and under the map a
/// legend strip: what made the map, the class colours with their goodness thresholds,
/// and the marks (robot, rings, cell size).
pub fn render_map_picture(
    map: &TerrainMap,
    options: &RenderOptions,
    safe_above: f32,
    unsafe_below: f32,
) -> RgbImage {
    let mut img = render_top_down(map, options);
    let g = map.geometry();
    let k = options.px_per_cell.max(1);
    let m_per_px = g.cell_m / k as f32;
    let to_px = |x_m: f32, y_m: f32| {
        (
            ((x_m - g.x_min_m) / m_per_px).round() as i64,
            ((g.y_max_m() - y_m) / m_per_px).round() as i64,
        )
    };
    let white = [255, 255, 255];
    let label = |img: &mut RgbImage, x: i64, y: i64, text: &str| {
        let (w, h) = text_size(text, LABEL_PX);
        fill_rect(img, x - 2, y, x + w as i64 + 2, y + h as i64, white);
        draw_text(img, x, y, LABEL_PX, [0, 0, 0], text);
    };
    if options.ring_every_m > 0.0 {
        // label every n-th ring, so that labels stand at least two text lines apart
        let ring_px = options.ring_every_m / m_per_px;
        let every = ((2.0 * LABEL_PX * 1.3) / ring_px).ceil().max(1.0) as usize;
        let (sin, cos) = RING_LABEL_DEG.to_radians().sin_cos();
        let far = (g.x_min_m.abs().max(g.x_min_m + g.cols as f32 * g.cell_m)).hypot(g.y_max_m());
        let mut i = every;
        while (i as f32) * options.ring_every_m <= far {
            let d = i as f32 * options.ring_every_m;
            let (x, y) = to_px(-d * sin, d * cos);
            let text = format!("{d} m");
            let (w, h) = text_size(&text, LABEL_PX);
            let (x, y) = (x - w as i64 / 2, y - h as i64 / 2);
            if x >= 0
                && y >= 0
                && x + (w as i64) < img.width as i64
                && y + (h as i64) < img.height as i64
            {
                label(&mut img, x, y, &text);
            }
            i += every;
        }
    }
    if options.scale_bar_m > 0.0 {
        let len = (options.scale_bar_m / m_per_px).round() as i64;
        let (x0, y0) = (k as i64, img.height as i64 - 2 * k as i64);
        let h = text_size("0", LABEL_PX).1 as i64;
        label(
            &mut img,
            x0 + len + 6,
            y0 - h / 2,
            &format!("{} m", options.scale_bar_m),
        );
    }
    let caption = options
        .caption
        .clone()
        .unwrap_or_else(|| "Parallax terrain map".to_string());
    let classes = class_entries(safe_above, unsafe_below);
    let marks = format!(
        "rings every {} m from the camera; triangle: robot; cell {} cm",
        options.ring_every_m,
        g.cell_m * 100.0
    );
    let mut entries: Vec<LegendEntry<'_>> = classes
        .iter()
        .map(|(t, rgb)| LegendEntry {
            swatch: Some(*rgb),
            text: t,
        })
        .collect();
    entries.push(LegendEntry {
        swatch: None,
        text: &marks,
    });
    let strip = legend_strip(img.width, &caption, &entries, LABEL_PX);
    stack_below(&img, &strip)
}

/// `image` (e.g. [`overlay_classes`]'s) with a legend strip under it: `caption` (what
/// made it) and the class colours with their goodness thresholds.
pub fn with_class_legend(
    image: &RgbImage,
    caption: &str,
    safe_above: f32,
    unsafe_below: f32,
) -> RgbImage {
    let classes = class_entries(safe_above, unsafe_below);
    let entries: Vec<LegendEntry<'_>> = classes[..3]
        .iter()
        .map(|(t, rgb)| LegendEntry {
            swatch: Some(*rgb),
            text: t,
        })
        .chain(std::iter::once(LegendEntry {
            swatch: None,
            text: "untinted: no point in a known cell",
        }))
        .collect();
    stack_below(
        image,
        &legend_strip(image.width, caption, &entries, LABEL_PX),
    )
}

/// The classes over the camera image: `ground_points` is the organised cloud of `image`
/// (one ground-frame point per pixel, row-major, non-finite for none); each pixel whose
/// point falls in a known cell is tinted with that cell's class colour.
pub fn overlay_classes(
    image: &RgbImage,
    ground_points: &[[f32; 3]],
    map: &TerrainMap,
) -> Result<RgbImage, TerrainError> {
    if ground_points.len() != image.width * image.height {
        return Err(TerrainError::CloudSize {
            points: ground_points.len(),
            width: image.width,
            height: image.height,
        });
    }
    let mut out = image.clone();
    for (i, p) in ground_points.iter().enumerate() {
        if let Some(class) = map.class_at(p[0], p[1]) {
            if class != CellClass::Unknown {
                let (x, y) = (i % image.width, i / image.width);
                out.put(
                    x,
                    y,
                    blend(image.get(x, y), class_rgb(class), OVERLAY_ALPHA),
                );
            }
        }
    }
    Ok(out)
}
