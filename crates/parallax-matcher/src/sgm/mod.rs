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
mod edge_cleanup;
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

use parallax_image::GrayImage;

use self::band::SgmBand;
use crate::api::DisparityMatcher;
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
    /// Each band's image rows (reused between frames).
    band_bounds: Vec<Range<usize>>,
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
        let (workers, pool) =
            crate::matcher::build_pool(params.threads, simd, crate::matcher::PoolFor::AllWorkers)?;
        Ok(Self {
            params,
            simd,
            workers,
            pool,
            bands: Vec::new(),
            band_speckle: Vec::new(),
            band_bounds: Vec::new(),
            speckle: SpeckleScratch::default(),
            fixed: Vec::new(),
        })
    }
}

impl DisparityMatcher for SemiGlobalMatcher {
    fn params(&self) -> &MatcherParams {
        &self.params
    }

    fn simd(&self) -> Simd {
        self.simd
    }

    fn threads(&self) -> usize {
        self.workers
    }

    fn memory_bytes(&self) -> usize {
        self.bands.iter().map(SgmBand::bytes).sum::<usize>()
            + 2 * self.fixed.capacity()
            + self.speckle.bytes()
            + self
                .band_speckle
                .iter()
                .map(SpeckleScratch::bytes)
                .sum::<usize>()
    }

    fn match_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
        speckle: bool,
    ) -> Result<(), MatchError> {
        self.run_rows(left, right, rows, speckle)
    }

    fn codes(&self) -> &[i16] {
        &self.fixed
    }
}
