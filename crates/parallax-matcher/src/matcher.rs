//! [`BlockMatcher`]: owns the thread pool and every per-frame buffer, splits rows
//! into bands (one per worker) and runs prefilter → kernel → post → speckle; each band
//! filters its own speckles, a short serial pass settles the regions across the seams.

use std::ops::Range;

use parallax_image::GrayImage;

use crate::api::DisparityMatcher;
use crate::band::{run_band, BandScratch, Frame};
use crate::codes::{code_to_px, INVALID_CODE, SUBPIXEL_SCALE};
use crate::error::MatchError;
use crate::geometry::Geometry;
use crate::params::{LrCheck, MatcherParams};
use crate::post::PostParams;
use crate::prefilter;
use crate::simd::{Simd, StagePath};
use crate::speckle::{self, OpenEdges, SpeckleScratch};
use crate::split::{band_chunks_mut, row_band};

/// A reusable matcher: the pool and all buffers are kept between frames, so after
/// the first frame of a given size no memory is allocated (except the returned
/// image of [`DisparityMatcher::compute`]; use [`DisparityMatcher::compute_into`] to avoid it).
pub struct BlockMatcher {
    params: MatcherParams,
    simd: Simd,
    workers: usize,
    /// `workers - 1` threads (none for one worker): the calling thread runs the first
    /// band of every stage itself, the pool the others.
    pool: Option<rayon::ThreadPool>,
    frame: Option<(Geometry, usize)>,
    left_pf: Vec<u8>,
    right_pf: Vec<u8>,
    bands: Vec<BandScratch>,
    fixed: Vec<i16>,
    /// One per band, and one for the seams.
    band_speckle: Vec<SpeckleScratch>,
    speckle: SpeckleScratch,
}

impl BlockMatcher {
    /// A matcher using the best instruction set of this CPU.
    pub fn new(params: MatcherParams) -> Result<Self, MatchError> {
        Self::with_simd(params, Simd::detect())
    }

    /// A matcher forced to one instruction set (tests, benchmarks).
    pub fn with_simd(params: MatcherParams, simd: Simd) -> Result<Self, MatchError> {
        params.validate_shared()?;
        params.validate_block()?;
        let (workers, pool) = build_pool(params.threads, simd, PoolFor::BesideCaller)?;
        Ok(Self {
            params,
            simd,
            workers,
            pool,
            frame: None,
            left_pf: Vec::new(),
            right_pf: Vec::new(),
            bands: Vec::new(),
            fixed: Vec::new(),
            band_speckle: Vec::new(),
            speckle: SpeckleScratch::default(),
        })
    }

    fn check(
        &self,
        left: &GrayImage,
        right: &GrayImage,
        rows: &Range<usize>,
    ) -> Result<(), MatchError> {
        check_pair(left, right, rows)?;
        let (w, h) = (left.width(), left.height());
        let win = self.params.correlation_window_size;
        let small = |reason: String| MatchError::ImageTooSmall {
            width: w,
            height: h,
            reason,
        };
        if w < win || h < win {
            return Err(small(format!(
                "the {win}x{win} correlation window does not fit"
            )));
        }
        if self.params.disparity_range > w {
            return Err(small(format!(
                "disparity_range {} is wider than the image",
                self.params.disparity_range
            )));
        }
        Ok(())
    }

    /// Computes `rows` into `self.fixed[..rows.len() * width]`; with `speckle`, also
    /// the speckle filter of every region inside `rows` (see `compute_rows_speckled`).
    fn run_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
        speckle: bool,
    ) -> Result<(), MatchError> {
        self.check(left, right, &rows)?;
        let (w, h) = (left.width(), left.height());
        let p = &self.params;
        let full_lr = p.lr_max_diff >= 0 && p.lr_check == LrCheck::Full;
        let g = Geometry::new(w, p.radius(), p.min_disparity, p.disparity_range)
            .with_full_right(full_lr);
        if self.frame != Some((g, h)) {
            let stride = g.stride();
            self.left_pf = vec![0; stride * h];
            self.right_pf = vec![0; stride * h];
            self.fixed = vec![INVALID_CODE; w * h];
            self.bands.resize_with(self.workers, BandScratch::default);
            self.band_speckle
                .resize_with(self.workers, SpeckleScratch::default);
            for b in &mut self.bands {
                b.prepare(&g);
            }
            self.frame = Some((g, h));
        }
        if rows.is_empty() {
            return Ok(());
        }
        let rad = g.radius as isize;
        let ylo = (rows.start as isize - rad - 1).max(0) as usize;
        let yhi = (rows.end as isize - 1 + rad).min(h as isize - 1) as usize;
        let stride = g.stride();
        let n_pf = yhi + 1 - ylo;
        let workers = self.workers;
        let (kind, size, cap) = (p.prefilter, p.prefilter_size, p.prefilter_cap);
        let post_params = PostParams::from_params(p);
        let speckle_size = if speckle { p.speckle_size } else { 0 };
        let speckle_thr = speckle::fixed_threshold(p.speckle_range_px);
        let simd = self.simd;
        let Self {
            pool,
            left_pf,
            right_pf,
            bands,
            fixed,
            band_speckle,
            speckle: seam_scratch,
            ..
        } = self;

        let spec = prefilter::PrefilterSpec {
            kind,
            size,
            cap,
            pad: g.pad,
            simd,
        };
        let pf_job = |(i, ((lc, rc), band)): PrefilterJob<'_>| {
            let y0 = ylo + row_band(n_pf, workers, i).start;
            for (k, (lrow, rrow)) in lc.chunks_mut(stride).zip(rc.chunks_mut(stride)).enumerate() {
                let y = y0 + k;
                prefilter::prefilter_row(&spec, left, y, lrow, &mut band.prefilter);
                prefilter::prefilter_row(&spec, right, y, rrow, &mut band.prefilter);
            }
        };
        let lpf = &mut left_pf[ylo * stride..(yhi + 1) * stride];
        let rpf = &mut right_pf[ylo * stride..(yhi + 1) * stride];
        let pf_items = band_chunks_mut(lpf, stride, workers)
            .zip(band_chunks_mut(rpf, stride, workers))
            .zip(bands.iter_mut())
            .enumerate();
        run_beside_caller(pool.as_ref(), pf_items, pf_job);

        let (lpf, rpf) = (&left_pf[..], &right_pf[..]);
        let band_job = |(i, (out, (band, sp))): BandJob<'_>| {
            let r = row_band(rows.len(), workers, i);
            let (y0, y1) = (rows.start + r.start, rows.start + r.end);
            let frame = Frame {
                simd,
                g: &g,
                height: h,
                cap,
                post: &post_params,
                lpf,
                rpf,
            };
            run_band(&frame, y0..y1, band, out);
            let open = OpenEdges {
                top: y0 > 0,
                bottom: y1 < h,
            };
            let (inv, thr) = (INVALID_CODE, speckle_thr);
            speckle::filter_band_fixed(simd, out, w, y1 - y0, inv, speckle_size, thr, open, sp);
        };
        let out = &mut fixed[..rows.len() * w];
        let band_items = band_chunks_mut(out, w, workers)
            .zip(bands.iter_mut().zip(band_speckle.iter_mut()))
            .enumerate();
        run_beside_caller(pool.as_ref(), band_items, band_job);
        if speckle_size > 0 {
            // the bands' first rows; empty bands (fewer rows than workers) start at the
            // end and are no seam
            let seams = (1..workers).map(|i| row_band(rows.len(), workers, i).start);
            let open = OpenEdges {
                top: rows.start > 0,
                bottom: rows.end < h,
            };
            speckle::resolve_seams_fixed(
                out,
                w,
                rows.len(),
                seams,
                open,
                INVALID_CODE,
                speckle_size,
                speckle_thr,
                seam_scratch,
            );
        }
        Ok(())
    }
}

impl DisparityMatcher for BlockMatcher {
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
        self.left_pf.capacity()
            + self.right_pf.capacity()
            + 2 * self.fixed.capacity()
            + self.bands.iter().map(BandScratch::bytes).sum::<usize>()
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

    /// Converts on the pool.
    fn codes_to_px(&self, out: &mut [f32]) {
        let fixed = &self.fixed[..out.len()];
        let chunk = out.len().div_ceil(self.workers).max(1);
        let simd = self.simd;
        let items = out.chunks_mut(chunk).zip(fixed.chunks(chunk));
        run_beside_caller(self.pool.as_ref(), items, |(o, f)| {
            fixed_to_float(simd, f, o)
        });
    }
}

/// One band work item: band index, its output rows, kernel and speckle scratch.
type BandJob<'a> = (
    usize,
    (&'a mut [i16], (&'a mut BandScratch, &'a mut SpeckleScratch)),
);

/// One prefilter work item: band index, left and right row chunks, band scratch.
type PrefilterJob<'a> = (usize, ((&'a mut [u8], &'a mut [u8]), &'a mut BandScratch));

/// [`code_to_px`] of every code, as a select that vectorises (8 wide with AVX2).
fn fixed_to_float(simd: Simd, fixed: &[i16], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if simd.stage_path() == StagePath::Avx2 {
        // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2.
        unsafe { fixed_to_float_avx2(fixed, out) };
        return;
    }
    fixed_to_float_body(fixed, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fixed_to_float_avx2(fixed: &[i16], out: &mut [f32]) {
    fixed_to_float_body(fixed, out);
}

#[inline(always)]
fn fixed_to_float_body(fixed: &[i16], out: &mut [f32]) {
    let invalid = code_to_px(INVALID_CODE);
    for (o, &v) in out.iter_mut().zip(fixed) {
        let px = f32::from(v) / SUBPIXEL_SCALE as f32;
        *o = if v == INVALID_CODE { invalid } else { px };
    }
}

/// Whose threads a matcher's pool serves: all its workers, or all but the calling thread,
/// which runs the first band of every stage itself ([`run_beside_caller`]).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum PoolFor {
    AllWorkers,
    BesideCaller,
}

/// The worker count of `threads` (0 = one per core) and its pool (none for one worker):
/// `workers` threads, or one fewer beside the caller; errors when `simd` does not run on
/// this CPU.
pub(crate) fn build_pool(
    threads: usize,
    simd: Simd,
    pool_for: PoolFor,
) -> Result<(usize, Option<rayon::ThreadPool>), MatchError> {
    let workers = worker_count(threads, simd)?;
    let size = match pool_for {
        PoolFor::AllWorkers => workers,
        PoolFor::BesideCaller => workers - 1,
    };
    let pool = (workers > 1).then(|| pool_of(size, workers)).transpose()?;
    Ok((workers, pool))
}

/// The workers of `threads` (0 = one per core); errors when `simd` does not run here.
fn worker_count(threads: usize, simd: Simd) -> Result<usize, MatchError> {
    if !simd.is_supported() {
        return Err(MatchError::Param {
            name: "simd",
            value: format!("{simd:?}"),
            allowed: "an instruction set this CPU supports".into(),
        });
    }
    Ok(if threads == 0 {
        rayon::current_num_threads().max(1)
    } else {
        threads
    })
}

/// A pool of `n` threads for a matcher of `workers` workers (named in the error).
fn pool_of(n: usize, workers: usize) -> Result<rayon::ThreadPool, MatchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| MatchError::ThreadPool {
            threads: workers,
            message: e.to_string(),
        })
}

/// Runs `job` on every item: the first on the calling thread, the others handed to
/// `pool` (all on the calling thread without one). From outside the pool this is one
/// hand-off per extra item and no wait for a pool thread to pick up the first one
/// (`install` would hand the whole loop over and put the caller to sleep).
fn run_beside_caller<T: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: impl Iterator<Item = T>,
    job: impl Fn(T) + Sync,
) {
    let Some(pool) = pool else {
        items.for_each(job);
        return;
    };
    let job = &job;
    pool.in_place_scope(|scope| {
        let mut items = items;
        let first = items.next();
        for item in items {
            scope.spawn(move |_| job(item));
        }
        if let Some(item) = first {
            job(item);
        }
    });
}

/// Both images the same size and `rows` inside them.
pub(crate) fn check_pair(
    left: &GrayImage,
    right: &GrayImage,
    rows: &Range<usize>,
) -> Result<(), MatchError> {
    if !left.same_size(right) {
        return Err(MatchError::SizeMismatch {
            lw: left.width(),
            lh: left.height(),
            rw: right.width(),
            rh: right.height(),
        });
    }
    if rows.start > rows.end || rows.end > left.height() {
        return Err(MatchError::Rows {
            start: rows.start,
            end: rows.end,
            height: left.height(),
        });
    }
    Ok(())
}
