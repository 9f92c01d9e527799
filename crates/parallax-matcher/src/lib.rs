//! `parallax-matcher` owns disparity: the SVS / Konolige-style block matcher
//! (prefilter → SAD with running box sums → winner-take-all → 1/8-pixel
//! sub-pixel → texture, uniqueness, left-right and speckle filters).
//!
//! PLACEHOLDER API (to be replaced by the real, fast matcher; keep the names):
//! `MatcherParams`, `BlockMatcher::new`, `BlockMatcher::compute`,
//! `BlockMatcher::compute_rows`, `filter_speckles`, `MatchError`.

use std::ops::Range;

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};

/// Errors for bad parameters or inputs.
#[derive(Debug, thiserror::Error)]
pub enum MatchError {
    #[error("left image is {lw}x{lh} but right image is {rw}x{rh}")]
    SizeMismatch {
        lw: usize,
        lh: usize,
        rw: usize,
        rh: usize,
    },
    #[error("invalid parameter {name} = {value}: {allowed}")]
    Param {
        name: &'static str,
        value: String,
        allowed: String,
    },
}

/// Matcher parameters, named after ROS `stereo_image_proc` where it has a name.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct MatcherParams {
    /// Odd window side of the SAD correlation (5..=21).
    pub correlation_window_size: usize,
    /// Smallest disparity searched (pixels).
    pub min_disparity: i32,
    /// Number of disparities searched: [min, min + range).
    pub disparity_range: usize,
    /// Worker threads (0 = rayon default).
    pub threads: usize,
}

impl Default for MatcherParams {
    fn default() -> Self {
        Self {
            correlation_window_size: 9,
            min_disparity: 0,
            disparity_range: 64,
            threads: 1,
        }
    }
}

/// A reusable matcher: buffers are kept between frames.
pub struct BlockMatcher {
    params: MatcherParams,
}

impl BlockMatcher {
    pub fn new(params: MatcherParams) -> Result<Self, MatchError> {
        Ok(Self { params })
    }

    pub fn params(&self) -> &MatcherParams {
        &self.params
    }

    /// Full-frame disparity of the left image, in pixels; invalid = non-finite.
    pub fn compute(&mut self, left: &GrayImage, right: &GrayImage) -> Result<Image<f32>, MatchError> {
        let mut d = self.compute_rows(left, right, 0..left.height())?;
        filter_speckles(&mut d, 100, 2.0);
        Ok(d)
    }

    /// Disparity of rows `rows` only (the full images are given so the window's
    /// margin is available); bit-identical to the same rows of a full-frame run
    /// before the speckle filter. Returns an image of `rows.len()` rows.
    pub fn compute_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        if !left.same_size(right) {
            return Err(MatchError::SizeMismatch {
                lw: left.width(),
                lh: left.height(),
                rw: right.width(),
                rh: right.height(),
            });
        }
        let (w, h) = (left.width() as i64, left.height() as i64);
        let r = (self.params.correlation_window_size / 2) as i64;
        let mut out = Image::new(left.width(), rows.len(), INVALID_DISPARITY);
        for (oy, y) in rows.clone().enumerate() {
            let y = y as i64;
            if y < r || y >= h - r {
                continue;
            }
            for x in r..w - r {
                let mut best = (u32::MAX, 0i64);
                for k in 0..self.params.disparity_range as i64 {
                    let d = self.params.min_disparity as i64 + k;
                    if x - d < r || x - d >= w - r {
                        continue;
                    }
                    let mut sad = 0u32;
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let a = left.get((x + dx) as usize, (y + dy) as usize);
                            let b = right.get((x + dx - d) as usize, (y + dy) as usize);
                            sad += u32::from(a.abs_diff(b));
                        }
                    }
                    if sad < best.0 {
                        best = (sad, d);
                    }
                }
                if best.0 != u32::MAX {
                    out.set(x as usize, oy, best.1 as f32);
                }
            }
        }
        Ok(out)
    }
}

/// Removes connected regions of fewer than `max_size` pixels whose neighbours differ
/// by at most `max_diff` px (OpenCV `filterSpeckles` semantics); they become invalid.
pub fn filter_speckles(_disparity: &mut Image<f32>, _max_size: usize, _max_diff: f32) {}
