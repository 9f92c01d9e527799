//! Text on an [`RgbImage`]: labels, legends and captions of the pictures Parallax writes
//! (maps, overlays, colourised disparity), in one embedded font so a picture's pixels do
//! not depend on the machine that draws it. Rasterised by `ab_glyph` (the rasteriser
//! `plotters` uses too) and blended by coverage.
//!
//! The font is DejaVu Sans (`assets/DejaVuSans.ttf`, Bitstream Vera licence, see
//! `assets/LICENSE-DejaVu.txt`).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use crate::RgbImage;

/// The embedded font (DejaVu Sans), also registered by the figures of `parallax-lab`.
pub static FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn font() -> Option<FontRef<'static>> {
    // The embedded bytes are a valid font (checked by a test); None only if they were not.
    FontRef::try_from_slice(FONT_TTF).ok()
}

/// Width and height (ascent + descent) of `text` at `size_px`, in pixels.
pub fn text_size(text: &str, size_px: f32) -> (usize, usize) {
    let Some(font) = font() else {
        return (0, 0);
    };
    let scaled = font.as_scaled(PxScale::from(size_px));
    let mut width = 0.0f32;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            width += scaled.kern(p, id);
        }
        width += scaled.h_advance(id);
        previous = Some(id);
    }
    let height = scaled.ascent() - scaled.descent();
    (width.ceil() as usize, height.ceil() as usize)
}

/// Draws `text` with its top-left corner at (`x`, `y`), `size_px` high, in `rgb`;
/// pixels outside the image are clipped. Returns the text's width in pixels.
pub fn draw_text(
    image: &mut RgbImage,
    x: i64,
    y: i64,
    size_px: f32,
    rgb: [u8; 3],
    text: &str,
) -> usize {
    let Some(font) = font() else {
        return 0;
    };
    let scale = PxScale::from(size_px);
    let scaled = font.as_scaled(scale);
    let baseline = y as f32 + scaled.ascent();
    let mut pen = x as f32;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(scale, ab_glyph::point(pen, baseline));
        pen += scaled.h_advance(id);
        previous = Some(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue; // a space
        };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let px = bounds.min.x as i64 + i64::from(gx);
            let py = bounds.min.y as i64 + i64::from(gy);
            if px < 0 || py < 0 || px as usize >= image.width || py as usize >= image.height {
                return;
            }
            let (px, py) = (px as usize, py as usize);
            let a = coverage.clamp(0.0, 1.0);
            let under = image.get(px, py);
            let mix = |u: u8, c: u8| (f32::from(u) * (1.0 - a) + f32::from(c) * a).round() as u8;
            image.put(
                px,
                py,
                [
                    mix(under[0], rgb[0]),
                    mix(under[1], rgb[1]),
                    mix(under[2], rgb[2]),
                ],
            );
        });
    }
    (pen - x as f32).ceil().max(0.0) as usize
}

/// Fills the rectangle [`x0`, `x1`) × [`y0`, `y1`), clipped to the image.
pub fn fill_rect(image: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, rgb: [u8; 3]) {
    for y in y0.max(0)..y1.min(image.height as i64) {
        for x in x0.max(0)..x1.min(image.width as i64) {
            image.put(x as usize, y as usize, rgb);
        }
    }
}

/// One entry of a [`legend_strip`]: a colour swatch (none: text only) and its words.
pub struct LegendEntry<'a> {
    pub swatch: Option<[u8; 3]>,
    pub text: &'a str,
}

/// `text` broken at spaces into lines no wider than `width` px at `size_px` (a word
/// wider than the line stands alone on its line).
pub fn wrap_words(text: &str, width: usize, size_px: f32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if text_size(&candidate, size_px).0 <= width || line.is_empty() {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// A legend entry placed on its line: x, swatch, text.
type PlacedEntry = (usize, Option<[u8; 3]>, String);

/// A white strip `width` wide holding the caption (what made the picture, wrapped to the
/// width) and the legend entries, flowed onto as many lines as they need (a text-only
/// entry wider than the strip is wrapped too); to be stacked under a picture with
/// [`stack_below`].
pub fn legend_strip(
    width: usize,
    caption: &str,
    entries: &[LegendEntry<'_>],
    size_px: f32,
) -> RgbImage {
    let pad = (size_px * 0.4).ceil() as usize;
    let line_h = (size_px * 1.35).ceil() as usize;
    let swatch = size_px.ceil() as usize;
    let usable = width.saturating_sub(2 * pad).max(1);
    let caption_lines = wrap_words(caption, usable, size_px);
    // lay the entries out first, to know how many lines they take
    let mut lines: Vec<Vec<PlacedEntry>> = vec![Vec::new()];
    let mut x = pad;
    for e in entries {
        let parts = match e.swatch {
            Some(_) => vec![e.text.to_string()],
            None => wrap_words(e.text, usable, size_px),
        };
        for (pi, part) in parts.into_iter().enumerate() {
            let w = e.swatch.map_or(0, |_| swatch + pad) + text_size(&part, size_px).0 + 2 * pad;
            if (x + w > width || pi > 0) && x > pad {
                lines.push(Vec::new());
                x = pad;
            }
            if let Some(line) = lines.last_mut() {
                line.push((x, e.swatch, part));
            }
            x += w;
        }
    }
    let height = pad + line_h * (caption_lines.len() + lines.len()) + pad;
    let mut strip = RgbImage::new(width, height, [255, 255, 255]);
    let black = [0, 0, 0];
    for (li, line) in caption_lines.iter().enumerate() {
        let y = (pad + line_h * li) as i64;
        draw_text(&mut strip, pad as i64, y, size_px, black, line);
    }
    for (li, line) in lines.iter().enumerate() {
        let y = (pad + line_h * (caption_lines.len() + li)) as i64;
        for (x, rgb, text) in line {
            let mut tx = *x as i64;
            if let Some(rgb) = rgb {
                let s = swatch as i64;
                fill_rect(&mut strip, tx, y + 1, tx + s, y + 1 + s, black);
                fill_rect(&mut strip, tx + 1, y + 2, tx + s - 1, y + s, *rgb);
                tx += s + pad as i64;
            }
            draw_text(&mut strip, tx, y, size_px, black, text);
        }
    }
    strip
}

/// `top` with `bottom` under it (the wider decides the width; the rest is white).
pub fn stack_below(top: &RgbImage, bottom: &RgbImage) -> RgbImage {
    let width = top.width.max(bottom.width);
    let mut out = RgbImage::new(width, top.height + bottom.height, [255, 255, 255]);
    for (img, y0) in [(top, 0), (bottom, top.height)] {
        for y in 0..img.height {
            let src = &img.data[y * img.width * 3..(y + 1) * img.width * 3];
            let i = ((y0 + y) * width) * 3;
            out.data[i..i + src.len()].copy_from_slice(src);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_loads_and_draws_ink() {
        assert!(font().is_some());
        let mut img = RgbImage::new(80, 24, [255, 255, 255]);
        let w = draw_text(&mut img, 2, 2, 16.0, [0, 0, 0], "1 m");
        assert!(w > 10 && w < 40, "{w}");
        let dark = img.data.chunks(3).filter(|p| p[0] < 128).count();
        assert!(dark > 15, "{dark} dark pixels");
        // wider text measures wider
        assert!(text_size("somewhat safe", 14.0).0 > text_size("safe", 14.0).0);
    }

    #[test]
    fn text_is_clipped_at_the_edges() {
        let mut img = RgbImage::new(10, 10, [255, 255, 255]);
        draw_text(&mut img, -20, -5, 30.0, [0, 0, 0], "WWW");
        draw_text(&mut img, 8, 8, 30.0, [0, 0, 0], "WWW");
    }

    #[test]
    fn legend_wraps_and_stacks_under_the_picture() {
        let entries: Vec<LegendEntry> = ["safe", "somewhat safe", "unsafe", "unknown"]
            .iter()
            .map(|t| LegendEntry {
                swatch: Some([10, 200, 10]),
                text: t,
            })
            .collect();
        let wide = legend_strip(600, "made by a test", &entries, 12.0);
        let narrow = legend_strip(90, "made by a test", &entries, 12.0);
        assert!(narrow.height > wide.height, "wrapping adds lines");
        let lines = wrap_words("a caption far wider than its strip, in words", 80, 12.0);
        assert!(lines.len() > 2, "{lines:?}");
        assert!(
            lines.iter().all(|l| text_size(l, 12.0).0 <= 80),
            "{lines:?}"
        );
        assert_eq!(
            lines.join(" "),
            "a caption far wider than its strip, in words"
        );
        let top = RgbImage::new(50, 20, [1, 2, 3]);
        let both = stack_below(&top, &wide);
        assert_eq!((both.width, both.height), (600, 20 + wide.height));
        assert_eq!(both.get(0, 0), [1, 2, 3]);
        assert_eq!(both.get(599, 0), [255, 255, 255]);
    }
}
