//! Splitting a frame into row bands, finishing a merged map, and the built-in test pair.
//!
//! The matcher guarantees that `BlockMatcher::compute_rows_speckled` over any rows is
//! bit-identical to the same rows of a full-frame run except for the speckle regions that
//! reach the band's edges: host 1 merges the bands and then runs [`finish_merged`], which
//! settles those regions across the seams, so the merged map equals `BlockMatcher::compute`'s.

use std::ops::Range;

use parallax_image::{GrayImage, Image};
use parallax_matcher::{MatcherParams, SpeckleScratch};

/// `n` contiguous bands covering `0..height`, as equal as possible (the first ones one row
/// longer when `height` is not a multiple of `n`). `n` = 0 is treated as 1.
pub fn split_rows(height: usize, n: usize) -> Vec<Range<usize>> {
    let n = n.max(1);
    let base = height / n;
    let extra = height % n;
    let mut start = 0;
    (0..n)
        .map(|i| {
            let len = base + usize::from(i < extra);
            let r = start..start + len;
            start += len;
            r
        })
        .collect()
}

/// Finishes a map merged from bands computed with `BlockMatcher::compute_rows_speckled`:
/// the speckle regions that reach a seam (`band_starts`: the first row of each band) are
/// settled over the whole map. Serial, but it only floods regions from the seam rows, each
/// fill bounded by the speckle size.
pub fn finish_merged(
    params: &MatcherParams,
    merged: &mut Image<f32>,
    band_starts: &[usize],
    scratch: &mut SpeckleScratch,
) {
    let (size, range) = (params.speckle_size, params.speckle_range_px);
    parallax_matcher::filter_speckles_seams(merged, size, range, band_starts, scratch);
}

/// Largest disparity of the built-in pair, px.
pub const BUILTIN_MAX_DISPARITY_PX: f32 = 24.0;
/// Smallest disparity of the built-in pair (top row, far away), px.
pub const BUILTIN_MIN_DISPARITY_PX: f32 = 2.0;
/// Cell of the value-noise texture, px.
const TEXTURE_CELL_PX: f32 = 3.0;

fn hash2(x: i64, y: i64) -> u32 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    (h >> 32) as u32
}

/// Smooth value noise in [0, 255] at continuous column `u` of row `y`.
fn texture(u: f32, y: usize) -> f32 {
    let gx = u / TEXTURE_CELL_PX;
    let gy = y as f32 / TEXTURE_CELL_PX;
    let (x0, y0) = (gx.floor(), gy.floor());
    let (fx, fy) = (gx - x0, gy - y0);
    let v = |dx: i64, dy: i64| (hash2(x0 as i64 + dx, y0 as i64 + dy) & 0xFF) as f32;
    let top = v(0, 0) * (1.0 - fx) + v(1, 0) * fx;
    let bottom = v(0, 1) * (1.0 - fx) + v(1, 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The built-in disparity field: a ground plane (disparity growing toward the bottom rows)
/// with a few raised blocks ("rocks"), px.
pub fn builtin_disparity(x: usize, y: usize, width: usize, height: usize) -> f32 {
    let fy = y as f32 / height.max(1) as f32;
    let ground = BUILTIN_MIN_DISPARITY_PX
        + (BUILTIN_MAX_DISPARITY_PX * 0.75 - BUILTIN_MIN_DISPARITY_PX) * fy;
    let (w, h) = (width as f32, height as f32);
    let rocks = [(0.25, 0.6, 0.08), (0.6, 0.75, 0.1), (0.8, 0.45, 0.06)];
    for (cx, cy, r) in rocks {
        let (dx, dy) = (x as f32 - cx * w, y as f32 - cy * h);
        if dx * dx + dy * dy < (r * w) * (r * w) {
            return BUILTIN_MAX_DISPARITY_PX.min(ground + 4.0);
        }
    }
    ground
}

/// Sides of the built-in pair, pixels (as the rendered rock field's).
pub const BUILTIN_SIDE_PX: std::ops::RangeInclusive<usize> = 8..=8192;

/// Errors unless `width` and `height` are within [`BUILTIN_SIDE_PX`]: the built-in pair is
/// drawn in memory, so `--width 100000 --height 100000` must not try to allocate 20 GB.
pub fn check_builtin_size(width: usize, height: usize) -> Result<(), crate::TransportError> {
    if BUILTIN_SIDE_PX.contains(&width) && BUILTIN_SIDE_PX.contains(&height) {
        Ok(())
    } else {
        Err(crate::TransportError::Invalid(format!(
            "built-in pair of {width}x{height}: each side must be {}..={} px",
            BUILTIN_SIDE_PX.start(),
            BUILTIN_SIDE_PX.end()
        )))
    }
}

/// A deterministic rectified pair of `width` x `height`: a value-noise texture seen by the
/// left camera, shifted in the right camera by [`builtin_disparity`].
pub fn builtin_pair(width: usize, height: usize) -> (GrayImage, GrayImage) {
    let left = GrayImage::from_fn(width, height, |x, y| texture(x as f32, y) as u8);
    let right = GrayImage::from_fn(width, height, |x, y| {
        texture(x as f32 + builtin_disparity(x, y, width, height), y) as u8
    });
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_rows_exactly_once() {
        for h in [0, 1, 7, 100, 479] {
            for n in 0..6 {
                let b = split_rows(h, n);
                assert_eq!(b.len(), n.max(1));
                assert_eq!(b.first().map(|r| r.start), Some(0));
                assert_eq!(b.last().map(|r| r.end), Some(h));
                for w in b.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                    assert!(w[0].len() >= w[1].len() && w[0].len() <= w[1].len() + 1);
                }
            }
        }
    }

    #[test]
    fn builtin_pair_is_deterministic_and_shifted() {
        let (l1, r1) = builtin_pair(64, 48);
        let (l2, r2) = builtin_pair(64, 48);
        assert_eq!(l1, l2);
        assert_eq!(r1, r2);
        assert_ne!(l1, r1);
        // On the top row (disparity 2 px) the right image is the left shifted by 2 px.
        let y = 0;
        let d = builtin_disparity(10, y, 64, 48);
        assert_eq!(d, BUILTIN_MIN_DISPARITY_PX);
        assert_eq!(r1.get(10, y), l1.get(12, y));
    }

    #[test]
    fn builtin_sizes_outside_the_range_are_errors() {
        assert!(check_builtin_size(320, 240).is_ok());
        assert!(check_builtin_size(8, 8192).is_ok());
        for (w, h) in [(0, 240), (7, 240), (320, 8193), (100_000, 100_000)] {
            let err = check_builtin_size(w, h).unwrap_err().to_string();
            assert!(err.contains(&format!("{w}x{h}")), "{err}");
        }
    }
}
