//! [`DisparityMatcher`]: the one API every matcher offers. A matcher only knows how to
//! match rows into its own 1/8-px code buffer; every output form (full frame or rows,
//! pixels or codes, into a caller's buffer or a new image) is built from that here, once.

use std::ops::Range;

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};

use crate::codes::{code_to_px, INVALID_CODE};
use crate::error::MatchError;
use crate::params::MatcherParams;
use crate::simd::Simd;

/// A reusable matcher: its pool and buffers are kept between frames, so after the first
/// frame of a given size the `_into` forms allocate nothing.
pub trait DisparityMatcher {
    /// The parameters the matcher was built with.
    fn params(&self) -> &MatcherParams;

    /// The instruction set its kernels run on.
    fn simd(&self) -> Simd;

    /// Worker threads in use.
    fn threads(&self) -> usize;

    /// Heap bytes held by the matcher's buffers (excluding the thread pool).
    fn memory_bytes(&self) -> usize;

    /// Matches `rows` of the pair (the full images are given so a window's or a path's
    /// context is available) into [`DisparityMatcher::codes`]`[..rows.len() * width]`.
    /// With `speckle`, the speckle regions that lie inside `rows` are filtered; regions
    /// reaching an open edge (`rows.start > 0`, `rows.end < height`) are left for
    /// [`crate::filter_speckles_seams`].
    fn match_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
        speckle: bool,
    ) -> Result<(), MatchError>;

    /// The codes of the last [`DisparityMatcher::match_rows`] (i16, 1/8 px, invalid =
    /// [`INVALID_CODE`]), row-major, `width` per row.
    fn codes(&self) -> &[i16];

    /// The first `out.len()` codes as pixels (invalid = +inf). A matcher with a pool may
    /// convert on it.
    fn codes_to_px(&self, out: &mut [f32]) {
        for (o, &c) in out.iter_mut().zip(self.codes()) {
            *o = code_to_px(c);
        }
    }

    /// Full-frame disparity of the left image, in pixels; invalid = +inf.
    fn compute(&mut self, left: &GrayImage, right: &GrayImage) -> Result<Image<f32>, MatchError> {
        let mut out = Image::new(0, 0, INVALID_DISPARITY);
        self.compute_into(left, right, &mut out)?;
        Ok(out)
    }

    /// [`DisparityMatcher::compute`] into `out` (resized only when the size changes).
    fn compute_into(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        out: &mut Image<f32>,
    ) -> Result<(), MatchError> {
        let h = left.height();
        self.match_rows(left, right, 0..h, true)?;
        if out.width() != left.width() || out.height() != h {
            *out = Image::new(left.width(), h, INVALID_DISPARITY);
        }
        self.codes_to_px(out.data_mut());
        Ok(())
    }

    /// Full-frame disparity in fixed point (i16, 1/8 px, invalid = [`INVALID_CODE`]).
    fn compute_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Image<i16>, MatchError> {
        let h = left.height();
        self.match_rows(left, right, 0..h, true)?;
        Ok(codes_image(self.codes(), left.width(), h))
    }

    /// Rows `rows` only, before the speckle filter: `rows.len()` rows. For the block
    /// matcher they are bit-identical to the same rows of a full frame before
    /// [`crate::filter_speckles`]; semi-global bands see their overlap rows as context.
    fn compute_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        rows_px(self, left, right, rows, false)
    }

    /// [`DisparityMatcher::compute_rows`] with the speckle regions inside `rows` filtered.
    /// Pasting the bands of any split together and running [`crate::filter_speckles_seams`]
    /// at the bands' first rows gives the block matcher's full-frame map bit for bit (the
    /// distributed engine's split).
    fn compute_rows_speckled(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        rows_px(self, left, right, rows, true)
    }

    /// [`DisparityMatcher::compute_rows_speckled`] in fixed point: the matcher's own codes,
    /// no conversion (what a worker sends).
    fn compute_rows_speckled_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<i16>, MatchError> {
        self.match_rows(left, right, rows.clone(), true)?;
        Ok(codes_image(self.codes(), left.width(), rows.len()))
    }
}

fn rows_px<M: DisparityMatcher + ?Sized>(
    m: &mut M,
    left: &GrayImage,
    right: &GrayImage,
    rows: Range<usize>,
    speckle: bool,
) -> Result<Image<f32>, MatchError> {
    m.match_rows(left, right, rows.clone(), speckle)?;
    let mut out = Image::new(left.width(), rows.len(), INVALID_DISPARITY);
    m.codes_to_px(out.data_mut());
    Ok(out)
}

fn codes_image(codes: &[i16], width: usize, rows: usize) -> Image<i16> {
    let mut out = Image::new(width, rows, INVALID_CODE);
    out.data_mut().copy_from_slice(&codes[..width * rows]);
    out
}
