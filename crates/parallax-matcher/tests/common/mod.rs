//! Deterministic test images shared by the matcher's tests and its benchmark.
#![allow(dead_code)] // each user takes its own subset

use parallax_image::{GrayImage, Image};

/// `len` bytes of xorshift64 noise from `seed` (made odd, so never the stuck state 0).
pub fn xorshift_bytes(len: usize, seed: u64) -> Vec<u8> {
    let mut s = seed | 1;
    (0..len)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        })
        .collect()
}

/// Right view of `left` for a constant disparity `d` (left(x) = right(x - d)).
pub fn shifted(left: &GrayImage, d: usize) -> GrayImage {
    Image::from_fn(left.width(), left.height(), |x, y| {
        left.get((x + d).min(left.width() - 1), y)
    })
}
