//! Pictures of float maps for people: disparity (or depth) through the Turbo colour map,
//! "no value" black, with a colour bar in the map's units and a caption saying what made
//! it ([`float_map_picture`]). For measurements use the PFM / 16-bit PNG files instead.

use crate::text::{draw_text, fill_rect, legend_strip, stack_below, text_size};
use crate::{Image, RgbImage};

/// The colour of "no value".
pub const NO_VALUE_RGB: [u8; 3] = [0, 0, 0];

/// Turbo (Google's rainbow-like, perceptually ordered map) at `t` in [0, 1], through its
/// published degree-5 polynomial approximation; `t` outside is clamped.
pub fn turbo_rgb(t: f32) -> [u8; 3] {
    let x = f64::from(t.clamp(0.0, 1.0));
    let v = [1.0, x, x * x, x * x * x, x.powi(4), x.powi(5)];
    let channel = |k: [f64; 6]| {
        let s: f64 = k.iter().zip(v).map(|(a, b)| a * b).sum();
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    [
        channel([
            0.13572138,
            4.61539260,
            -42.66032258,
            132.13108234,
            -152.94239396,
            59.28637943,
        ]),
        channel([
            0.09140261,
            2.19418839,
            4.84296658,
            -14.18503333,
            4.27729857,
            2.82956604,
        ]),
        channel([
            0.10667330,
            12.64194608,
            -60.58204836,
            110.36276771,
            -89.90310912,
            27.34824973,
        ]),
    ]
}

/// The finite values' range of `map` (`None` when it has none): the 1st and 99th
/// percentiles, so a few outliers do not wash the picture out.
pub fn robust_range(map: &Image<f32>) -> Option<(f32, f32)> {
    let mut v: Vec<f32> = map
        .data()
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return None;
    }
    let at = |q: f64, v: &mut Vec<f32>| {
        let i = ((v.len() - 1) as f64 * q).round() as usize;
        *v.select_nth_unstable_by(i, f32::total_cmp).1
    };
    let (lo, hi) = (at(0.01, &mut v), at(0.99, &mut v));
    Some(if hi > lo { (lo, hi) } else { (lo, lo + 1.0) })
}

/// `map` coloured by Turbo over [`lo`, `hi`] (`near_is_warm`: high values red, as for
/// disparity, where near is large; else reversed, as for depth); non-finite black.
pub fn colourise(map: &Image<f32>, lo: f32, hi: f32, high_is_warm: bool) -> RgbImage {
    let mut out = RgbImage::new(map.width(), map.height(), NO_VALUE_RGB);
    let span = (hi - lo).max(f32::EPSILON);
    for y in 0..map.height() {
        for x in 0..map.width() {
            let v = map.get(x, y);
            if v.is_finite() {
                let t = (v - lo) / span;
                out.put(x, y, turbo_rgb(if high_is_warm { t } else { 1.0 - t }));
            }
        }
    }
    out
}

/// The picture of a float map: [`colourise`] over its [`robust_range`], then a colour bar
/// with tick labels in `unit`, and `caption` (what made it) with the colour of "no value".
pub fn float_map_picture(
    map: &Image<f32>,
    caption: &str,
    unit: &str,
    high_is_warm: bool,
) -> RgbImage {
    let size_px = 13.0;
    let (lo, hi) = robust_range(map).unwrap_or((0.0, 1.0));
    let image = colourise(map, lo, hi, high_is_warm);
    // the bar: a gradient under the image with five labelled ticks
    let (w, pad) = (image.width.max(120), 8usize);
    let (_, text_h) = text_size("0", size_px);
    let bar_h = 12usize;
    let mut bar = RgbImage::new(w, pad + bar_h + 4 + text_h + pad, [255, 255, 255]);
    let (x0, x1) = (pad, w - pad);
    for x in x0..x1 {
        let t = (x - x0) as f32 / (x1 - x0 - 1).max(1) as f32;
        let rgb = turbo_rgb(if high_is_warm { t } else { 1.0 - t });
        fill_rect(
            &mut bar,
            x as i64,
            pad as i64,
            x as i64 + 1,
            (pad + bar_h) as i64,
            rgb,
        );
    }
    for i in 0..5 {
        let t = i as f32 / 4.0;
        let value = lo + t * (hi - lo);
        let label = if i == 4 {
            format!("{value:.1} {unit}")
        } else {
            format!("{value:.1}")
        };
        let (lw, _) = text_size(&label, size_px);
        let x = x0 as f32 + t * (x1 - x0 - 1) as f32;
        let lx = (x as i64 - lw as i64 / 2).clamp(0, (w - lw) as i64);
        fill_rect(
            &mut bar,
            x as i64,
            (pad + bar_h) as i64,
            x as i64 + 1,
            (pad + bar_h + 3) as i64,
            [0, 0, 0],
        );
        draw_text(
            &mut bar,
            lx,
            (pad + bar_h + 4) as i64,
            size_px,
            [0, 0, 0],
            &label,
        );
    }
    let note = format!("{caption}; black: no value; colours clipped to the 1-99 % range");
    let strip = legend_strip(w, &note, &[], size_px);
    stack_below(&stack_below(&image, &bar), &strip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turbo_runs_from_dark_blue_through_green_to_dark_red() {
        let (a, m, b) = (turbo_rgb(0.15), turbo_rgb(0.5), turbo_rgb(0.95));
        assert!(a[2] > a[0] && a[2] > a[1], "{a:?}");
        assert!(m[1] > m[0] && m[1] > m[2], "{m:?}");
        assert!(b[0] > b[1] && b[0] > b[2], "{b:?}");
        assert_eq!(turbo_rgb(-3.0), turbo_rgb(0.0));
        assert!(turbo_rgb(0.0).iter().all(|&c| c < 60), "starts dark");
    }

    #[test]
    fn colourised_map_is_black_where_there_is_no_value_and_has_a_bar() {
        let mut map = Image::<f32>::new(64, 16, 0.0);
        for y in 0..16 {
            for x in 0..64 {
                map.set(x, y, if x < 4 { f32::INFINITY } else { x as f32 });
            }
        }
        let c = colourise(&map, 4.0, 63.0, true);
        assert_eq!(c.get(0, 0), NO_VALUE_RGB);
        assert_ne!(c.get(10, 0), c.get(60, 0));
        let pic = float_map_picture(&map, "made by a test", "px", true);
        assert!(pic.width >= 120 && pic.height > 16 + 30);
        assert_eq!(robust_range(&Image::<f32>::new(3, 3, f32::NAN)), None);
    }
}
