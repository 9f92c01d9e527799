//! Drawing a map as the paper drew it: top-down, robot at the bottom, forward up; green
//! safe, yellow somewhat safe, red unsafe, grey unknown; range rings every metre and a
//! scale bar ([`render_top_down`]), and the classes over the left image
//! ([`overlay_classes`]). No text: pixel-drawn marks only.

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

/// Options of [`render_top_down`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Pixels per cell side (≥ 1).
    pub px_per_cell: usize,
    /// Range-ring spacing around the robot, m (≤ 0: no rings).
    pub ring_every_m: f32,
    /// Length of the scale bar, m (≤ 0: no bar).
    pub scale_bar_m: f32,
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
        }
    }
}

fn blend(a: [u8; 3], b: [u8; 3], alpha: f32) -> [u8; 3] {
    let mix = |x: u8, y: u8| (f32::from(x) * (1.0 - alpha) + f32::from(y) * alpha).round() as u8;
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

fn fill_rect(img: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, rgb: [u8; 3]) {
    for y in y0.max(0)..y1.min(img.height as i64) {
        for x in x0.max(0)..x1.min(img.width as i64) {
            img.put(x as usize, y as usize, rgb);
        }
    }
}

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
