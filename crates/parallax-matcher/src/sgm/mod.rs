//! Semi-global matching (Hirschmüller 2008) beside the block matcher: census cost,
//! aggregation along 8 paths (or 5 in one pass), winner-take-all, 1/8-px parabola
//! sub-pixel, uniqueness, left-right check and speckle filter, every rejected pixel
//! [`INVALID_CODE`]. Files: `params` (settings, bounds), `census`, `lanes` (one vector
//! type per instruction set), `aggregate` (the path recurrence), `wta` (the decision),
//! `band` (one band's passes); this file owns the bands, threads and the public API.

mod aggregate;
mod band;
mod bands;
mod buffers;
mod census;
mod cost;
mod kernels;
mod lanes;
#[cfg(target_arch = "x86_64")]
mod lanes_x86;
mod median;
pub(crate) mod params;
mod wta;
#[cfg(target_arch = "x86_64")]
mod x86;

use std::ops::Range;

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};

use self::band::SgmBand;
use crate::codes::{code_to_px, INVALID_CODE};
use crate::error::MatchError;
use crate::params::MatcherParams;
use crate::simd::Simd;
use crate::speckle::SpeckleScratch;

/// A reusable semi-global matcher: the pool and every buffer are kept between frames.
///
/// With one thread and a cost volume under `sgm.max_volume_bytes` the frame is one band
/// and the map is the textbook one. Otherwise rows are cut into bands (one per thread,
/// more if memory asks), each matched with `sgm.band_overlap_rows` rows of context above
/// and below so that the vertical paths arrive settled; the seams differ from the
/// one-band map in a small fraction of pixels (measured in `docs/sgm.md`).
pub struct SemiGlobalMatcher {
    params: MatcherParams,
    simd: Simd,
    workers: usize,
    pool: Option<rayon::ThreadPool>,
    bands: Vec<SgmBand>,
    band_speckle: Vec<SpeckleScratch>,
    speckle: SpeckleScratch,
    fixed: Vec<i16>,
}

impl SemiGlobalMatcher {
    /// A matcher using the best instruction set of this CPU.
    pub fn new(params: MatcherParams) -> Result<Self, MatchError> {
        Self::with_simd(params, Simd::detect())
    }

    /// A matcher forced to one instruction set (tests, benchmarks).
    pub fn with_simd(params: MatcherParams, simd: Simd) -> Result<Self, MatchError> {
        params.validate_shared()?;
        params.sgm.validate()?;
        if params.uniqueness_ratio > 99 {
            return Err(MatchError::Param {
                name: "uniqueness_ratio",
                value: params.uniqueness_ratio.to_string(),
                allowed: "0..=99 percent".into(),
            });
        }
        // every valid path cost must stay below the saturated u8 (see `params`)
        let s = &params.sgm;
        let cap = u32::from(params.prefilter_cap.clamp(1, crate::PREFILTER_CAP_MAX));
        let cost_max = (s.census_width * s.census_height - 1) as u32
            + 2 * cap * u32::from(s.gradient_weight) / 16;
        if cost_max + u32::from(s.p2) > 254 {
            return Err(MatchError::Param {
                name: "p2/gradient_weight",
                value: format!("{}/{}", s.p2, s.gradient_weight),
                allowed: format!("largest cost {cost_max} + p2 <= 254: lower p2, gradient_weight or prefilter_cap"),
            });
        }
        let (workers, pool) = crate::matcher::build_pool(params.threads, simd)?;
        Ok(Self {
            params,
            simd,
            workers,
            pool,
            bands: Vec::new(),
            band_speckle: Vec::new(),
            speckle: SpeckleScratch::default(),
            fixed: Vec::new(),
        })
    }

    pub fn params(&self) -> &MatcherParams {
        &self.params
    }

    /// The instruction set in use.
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Worker threads in use.
    pub fn threads(&self) -> usize {
        self.workers
    }

    /// Heap bytes held by the matcher's buffers (excluding the thread pool).
    pub fn memory_bytes(&self) -> usize {
        self.bands.iter().map(SgmBand::bytes).sum::<usize>()
            + 2 * self.fixed.capacity()
            + self.speckle.bytes()
            + self
                .band_speckle
                .iter()
                .map(SpeckleScratch::bytes)
                .sum::<usize>()
    }

    /// Full-frame disparity of the left image, in pixels; invalid = +inf.
    pub fn compute(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Image<f32>, MatchError> {
        let mut out = Image::new(0, 0, INVALID_DISPARITY);
        self.compute_into(left, right, &mut out)?;
        Ok(out)
    }

    /// [`SemiGlobalMatcher::compute`] into `out` (resized only when the size changes).
    pub fn compute_into(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        out: &mut Image<f32>,
    ) -> Result<(), MatchError> {
        let h = left.height();
        self.run_rows(left, right, 0..h, true)?;
        if out.width() != left.width() || out.height() != h {
            *out = Image::new(left.width(), h, INVALID_DISPARITY);
        }
        for (o, &c) in out.data_mut().iter_mut().zip(&self.fixed) {
            *o = code_to_px(c);
        }
        Ok(())
    }

    /// Full-frame disparity in fixed point (i16, 1/8 px, invalid = [`INVALID_CODE`]).
    pub fn compute_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Image<i16>, MatchError> {
        let h = left.height();
        self.run_rows(left, right, 0..h, true)?;
        Ok(self.fixed_image(left.width(), h))
    }

    /// Rows `rows` only, matched with the band overlap as context, before the speckle
    /// filter. Returns `rows.len()` rows.
    pub fn compute_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        self.run_rows(left, right, rows.clone(), false)?;
        Ok(self.fixed_image(left.width(), rows.len()).map(code_to_px))
    }

    /// [`SemiGlobalMatcher::compute_rows`] with the speckle regions inside `rows`
    /// filtered (regions reaching an open edge are left for
    /// [`crate::filter_speckles_seams`], as the block matcher does).
    pub fn compute_rows_speckled(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        self.run_rows(left, right, rows.clone(), true)?;
        Ok(self.fixed_image(left.width(), rows.len()).map(code_to_px))
    }

    /// [`SemiGlobalMatcher::compute_rows_speckled`] in fixed point.
    pub fn compute_rows_speckled_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<i16>, MatchError> {
        self.run_rows(left, right, rows.clone(), true)?;
        Ok(self.fixed_image(left.width(), rows.len()))
    }

    fn fixed_image(&self, w: usize, rows: usize) -> Image<i16> {
        let mut out = Image::new(w, rows, INVALID_CODE);
        out.data_mut().copy_from_slice(&self.fixed[..w * rows]);
        out
    }
}
