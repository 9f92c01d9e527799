//! The textured test pair: a value-noise texture seen by the left camera and shifted in the
//! right camera by a known disparity field (a ground plane and a few raised blocks). Cheap
//! to draw at any size, so `parallax distributed --scene texture` and the distributed tests
//! use it where the rendered rock field would cost more than the matching.

use std::ops::RangeInclusive;

use parallax_image::GrayImage;

/// Largest disparity of the textured pair, px.
pub const TEXTURE_MAX_DISPARITY_PX: f32 = 24.0;
/// Smallest disparity of the textured pair (top row, far away), px.
pub const TEXTURE_MIN_DISPARITY_PX: f32 = 2.0;
/// Sides of the textured pair, pixels (as the rendered rock field's).
pub const TEXTURE_SIDE_PX: RangeInclusive<usize> = 8..=8192;
/// Cell of the value-noise texture, px.
const TEXTURE_CELL_PX: f32 = 3.0;

/// A side of the textured pair outside [`TEXTURE_SIDE_PX`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "invalid argument: built-in pair of {width}x{height}: each side must be {}..={} px",
    TEXTURE_SIDE_PX.start(),
    TEXTURE_SIDE_PX.end()
)]
pub struct TextureSizeError {
    pub width: usize,
    pub height: usize,
}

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

/// The disparity field of the textured pair: a ground plane (disparity growing toward the
/// bottom rows) with a few raised blocks ("rocks"), px.
pub fn texture_disparity(x: usize, y: usize, width: usize, height: usize) -> f32 {
    let fy = y as f32 / height.max(1) as f32;
    let ground = TEXTURE_MIN_DISPARITY_PX
        + (TEXTURE_MAX_DISPARITY_PX * 0.75 - TEXTURE_MIN_DISPARITY_PX) * fy;
    let (w, h) = (width as f32, height as f32);
    let rocks = [(0.25, 0.6, 0.08), (0.6, 0.75, 0.1), (0.8, 0.45, 0.06)];
    for (cx, cy, r) in rocks {
        let (dx, dy) = (x as f32 - cx * w, y as f32 - cy * h);
        if dx * dx + dy * dy < (r * w) * (r * w) {
            return TEXTURE_MAX_DISPARITY_PX.min(ground + 4.0);
        }
    }
    ground
}

/// Errors unless `width` and `height` are within [`TEXTURE_SIDE_PX`]: the pair is drawn in
/// memory, so a size of 100000 x 100000 must not try to allocate 20 GB.
pub fn check_texture_size(width: usize, height: usize) -> Result<(), TextureSizeError> {
    if TEXTURE_SIDE_PX.contains(&width) && TEXTURE_SIDE_PX.contains(&height) {
        Ok(())
    } else {
        Err(TextureSizeError { width, height })
    }
}

/// The deterministic rectified pair of `width` x `height` (each side in
/// [`TEXTURE_SIDE_PX`]): the value-noise texture seen by the left camera, shifted in the
/// right camera by [`texture_disparity`].
pub fn texture_pair(
    width: usize,
    height: usize,
) -> Result<(GrayImage, GrayImage), TextureSizeError> {
    check_texture_size(width, height)?;
    let left = GrayImage::from_fn(width, height, |x, y| texture(x as f32, y) as u8);
    let right = GrayImage::from_fn(width, height, |x, y| {
        texture(x as f32 + texture_disparity(x, y, width, height), y) as u8
    });
    Ok((left, right))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_pair_is_deterministic_and_shifted() {
        let (l1, r1) = texture_pair(64, 48).unwrap();
        let (l2, r2) = texture_pair(64, 48).unwrap();
        assert_eq!(l1, l2);
        assert_eq!(r1, r2);
        assert_ne!(l1, r1);
        // On the top row (disparity 2 px) the right image is the left shifted by 2 px.
        let y = 0;
        let d = texture_disparity(10, y, 64, 48);
        assert_eq!(d, TEXTURE_MIN_DISPARITY_PX);
        assert_eq!(r1.get(10, y), l1.get(12, y));
    }

    /// The pixels of the pair as it was first drawn (in `parallax-transport`), pinned by a
    /// digest so that moving or refactoring it cannot change them.
    #[test]
    fn texture_pair_pixels_are_pinned() {
        let (l, r) = texture_pair(80, 61).unwrap();
        let digest = |img: &GrayImage| {
            img.data().iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
                (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
            })
        };
        assert_eq!((digest(&l), digest(&r)), PINNED_80X61);
    }

    /// FNV-1a of the left and right pixels of the 80x61 pair.
    const PINNED_80X61: (u64, u64) = (0x7f8b_a3fd_9fe1_e219, 0xcb3d_58f7_d7e1_d5f7);

    #[test]
    fn sizes_outside_the_range_are_errors() {
        assert!(check_texture_size(320, 240).is_ok());
        assert!(check_texture_size(8, 8192).is_ok());
        for (w, h) in [(0, 240), (7, 240), (320, 8193), (100_000, 100_000)] {
            let err = check_texture_size(w, h).unwrap_err();
            assert_eq!(
                err,
                TextureSizeError {
                    width: w,
                    height: h
                }
            );
            assert_eq!(texture_pair(w, h).unwrap_err(), err);
            assert_eq!(
                err.to_string(),
                format!(
                    "invalid argument: built-in pair of {w}x{h}: each side must be 8..=8192 px"
                )
            );
        }
    }
}
