//! `parallax-image` owns the one image type of Parallax and its file formats:
//! 8/16-bit grey loading (luminance), PFM float maps (Middlebury 2014), 16-bit
//! KITTI-style disparity PNGs and decimation. (The camera/ground frames are
//! `parallax-geometry`'s.)
//!
//! Disparity convention everywhere in Parallax: an `Image<f32>` in pixels,
//! `d = x_left - x_right`, and a non-finite value (`f32::INFINITY`, see
//! [`INVALID_DISPARITY`]) means "no value" — never zero.

pub mod atomic;
pub mod colour;
mod convert;
mod decimate;
mod error;
mod image;
mod io;
mod pfm;
mod size;
pub mod testdata;
pub mod text;

pub use convert::{gray_to_rgb, read_disparity};
pub use decimate::{decimate_gray, decimate_mean_f32, decimation_steps};
pub use error::ImageError;
pub use image::{FloatImage, GrayImage, Image};
pub use io::{
    decode_gray, load_gray, load_gray_u16, load_rgb, luma_601, luma_png, read_disparity_png16,
    save_gray_png, save_rgb_png, write_depth_png16_mm, write_disparity_png16, RgbImage,
};
pub use pfm::{read_pfm, write_pfm};
pub use size::{parse_pair_x, split_pair_x, ImageSize};

/// Marker for "no disparity" in float maps; any non-finite value is treated as invalid.
pub const INVALID_DISPARITY: f32 = f32::INFINITY;
