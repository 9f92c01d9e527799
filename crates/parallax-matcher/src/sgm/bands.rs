//! The bands of a frame: how many (threads, memory bound), their context rows, running them
//! on the pool (one scratch per worker), the median with one row more on each side, and the
//! speckle filter per band and across the seams.

use std::ops::Range;

use parallax_image::GrayImage;

use super::band::{BandSpec, SgmBand};
use super::edge_cleanup::{cleanup_row, EdgeCleanup};
use super::median;
use super::params::{self, padded_lanes};
use super::wta::WtaParams;
use super::SemiGlobalMatcher;
use crate::codes::INVALID_CODE;
use crate::error::MatchError;
use crate::speckle::{self, OpenEdges, SpeckleScratch};
use crate::split::row_band;

impl SemiGlobalMatcher {
    /// Bands of `rows`: at least one per worker, more when one band's cost volume would
    /// pass `max_volume_bytes`.
    fn band_count(&self, width: usize, rows: usize) -> usize {
        let s = &self.params.sgm;
        let mut n = self.workers.max(1);
        if s.paths == params::SgmPaths::Paths8 && s.max_volume_bytes > 0 {
            // per context row: the u16 sums and the u8 costs of every lane
            let row_bytes = width * padded_lanes(self.params.disparity_range, self.simd) * 3;
            let fit =
                (s.max_volume_bytes / row_bytes.max(1)).saturating_sub(2 * s.band_overlap_rows);
            n = n.max(rows.div_ceil(fit.max(1)));
        }
        n.min(rows.max(1))
    }

    pub(super) fn run_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
        speckle: bool,
    ) -> Result<(), MatchError> {
        crate::matcher::check_pair(left, right, &rows)?;
        let (w, h) = (left.width(), left.height());
        let p = &self.params;
        if w == 0 || h == 0 {
            return Err(MatchError::ImageTooSmall {
                width: w,
                height: h,
                reason: "the images have no pixels".into(),
            });
        }
        if p.disparity_range > w {
            return Err(MatchError::ImageTooSmall {
                width: w,
                height: h,
                reason: format!(
                    "disparity_range {} is wider than the image",
                    p.disparity_range
                ),
            });
        }
        let spec = BandSpec {
            simd: self.simd,
            paths: p.sgm.paths,
            census_radius: p.sgm.census_radius(),
            // validated: 1 <= p1 < p2 <= P2_MAX < 256
            p1: p.sgm.p1 as u8,
            p2_by_step: p.sgm.p2_by_step(),
            p2_adaptive: p.sgm.p2_gamma > 0,
            grad_weight: p.sgm.gradient_weight,
            grad_cap: p.prefilter_cap,
            wta: WtaParams {
                min_d: p.min_disparity,
                range: p.disparity_range,
                dp: padded_lanes(p.disparity_range, self.simd),
                uniqueness_ratio: p.uniqueness_ratio,
                lr_max_diff: p.lr_max_diff,
                reject_cut_range: p.sgm.reject_cut_range,
            },
        };
        let n_bands = self.band_count(w, rows.len());
        let overlap = p.sgm.band_overlap_rows;
        let median = p.sgm.median_filter;
        let edges = EdgeCleanup {
            radius: usize::from(p.sgm.edge_cleanup_radius),
            min_step: p.sgm.edge_cleanup_step,
        };
        let speckle_size = if speckle { p.speckle_size } else { 0 };
        let thr = speckle::fixed_threshold(p.speckle_range_px);
        let workers = self.workers;
        self.fixed.resize(w * h.max(rows.len()), INVALID_CODE);
        if rows.is_empty() {
            return Ok(());
        }
        self.bands
            .resize_with(workers.min(n_bands), SgmBand::default);
        self.band_speckle
            .resize_with(workers.min(n_bands), SpeckleScratch::default);
        let Self {
            pool,
            bands,
            band_speckle,
            band_bounds,
            speckle: seam_scratch,
            fixed,
            ..
        } = self;
        let out = &mut fixed[..rows.len() * w];
        balanced_bands(&rows, n_bands, overlap, p.sgm.paths, band_bounds);
        let band_rows = |i: usize| band_bounds[i].clone();
        let job = |i: usize, chunk: &mut [i16], band: &mut SgmBand, sp: &mut SpeckleScratch| {
            let own = band_rows(i);
            if median {
                // one row more on each side, so the median of the band's edge rows sees
                // the same neighbours as in one band
                let ext = own.start.saturating_sub(1)..(own.end + 1).min(h);
                let context = ext.start.saturating_sub(overlap)..(ext.end + overlap).min(h);
                let mut rows = std::mem::take(&mut band.decided);
                rows.resize(ext.len() * w, INVALID_CODE);
                band.run(&spec, left, right, context, ext.clone(), &mut rows);
                median::median_3x3(&mut rows, w, ext.len(), &mut band.median_scratch);
                let skip = (own.start - ext.start) * w;
                chunk.copy_from_slice(&rows[skip..skip + own.len() * w]);
                band.decided = rows;
            } else {
                let context = own.start.saturating_sub(overlap)..(own.end + overlap).min(h);
                band.run(&spec, left, right, context, own.clone(), chunk);
            }
            if edges.radius > 0 {
                // after the median (which would refill single pixels), before the speckle
                // filter (which then drops what the cleanup cut off)
                for (k, row) in chunk.chunks_exact_mut(w).enumerate() {
                    cleanup_row(&edges, row, left.row(own.start + k), &mut band.edge_scratch);
                }
            }
            let open = OpenEdges {
                top: own.start > 0,
                bottom: own.end < h,
            };
            speckle::filter_band_fixed(
                spec.simd,
                chunk,
                w,
                own.len(),
                INVALID_CODE,
                speckle_size,
                thr,
                open,
                sp,
            );
        };
        // bands in groups of `workers` (one group unless memory asked for strips), each
        // group on the pool with one scratch per worker
        let mut rest = out;
        for first in (0..n_bands).step_by(workers.max(1)) {
            let group = &band_bounds[first..(first + workers.max(1)).min(n_bands)];
            let rows_in_group: usize = group.iter().map(ExactSizeIterator::len).sum();
            let (chunk, tail) = std::mem::take(&mut rest).split_at_mut(rows_in_group * w);
            rest = tail;
            let k = group.len();
            let (bands, sps) = (&mut bands[..k], &mut band_speckle[..k]);
            match pool {
                Some(pool) => pool.install(|| run_group(first, group, w, chunk, bands, sps, &job)),
                None => run_group(first, group, w, chunk, bands, sps, &job),
            }
        }
        if speckle_size > 0 && n_bands > 1 {
            let seams = band_bounds[1..].iter().map(|b| b.start - rows.start);
            let open = OpenEdges {
                top: rows.start > 0,
                bottom: rows.end < h,
            };
            let out = &mut fixed[..rows.len() * w];
            speckle::resolve_seams_fixed(
                out,
                w,
                rows.len(),
                seams,
                open,
                INVALID_CODE,
                speckle_size,
                thr,
                seam_scratch,
            );
        }
        Ok(())
    }
}

/// A context row's time in quarters of a band row's: it is censused, costed and
/// aggregated, but not decided, median-filtered or speckle-filtered (about a quarter of a
/// row's time).
const CONTEXT_ROW_WEIGHT_QUARTERS: usize = 3;

/// The image rows of each of `n` bands of `rows` into
/// `bounds`. Eight paths: the even split ([`row_band`]), as the distributed engine's hosts
/// use. Five paths read context only above a band, so the first band of a frame has none:
/// it gets more rows, so that every band matches about as many rows, context included
/// (two threads: the top band 3·(overlap + 1)/8 rows longer than an even split's).
fn balanced_bands(
    rows: &Range<usize>,
    n: usize,
    overlap: usize,
    paths: params::SgmPaths,
    bounds: &mut Vec<Range<usize>>,
) {
    let even = |i: usize| {
        let r = row_band(rows.len(), n, i);
        rows.start + r.start..rows.start + r.end
    };
    bounds.clear();
    bounds.extend((0..n).map(even));
    if paths != params::SgmPaths::Paths5 || n < 2 {
        return;
    }
    // cost of rows s..e in quarter rows: the rows, and the context above (the overlap and
    // the median's extra row)
    let cost = |s: usize, e: usize| 4 * (e - s) + CONTEXT_ROW_WEIGHT_QUARTERS * s.min(overlap + 1);
    // the greedy cut into bands no costlier than `t`: whether it covers the rows in at
    // most n bands
    let cut = |t: usize, bounds: &mut Vec<Range<usize>>| -> bool {
        bounds.clear();
        let mut s = rows.start;
        for _ in 0..n {
            if s == rows.end {
                break;
            }
            // cost grows by 4 per row: the longest band from s within t (at least one row)
            let fixed = cost(s, s);
            let len = (t.saturating_sub(fixed) / 4).clamp(1, rows.end - s);
            bounds.push(s..s + len);
            s += len;
        }
        s == rows.end
    };
    // one band of every row fits in `hi`: the least t whose cut covers the rows
    let (mut lo, mut hi) = (0, cost(rows.start, rows.end));
    while lo < hi {
        let mid = (lo + hi) / 2;
        if cut(mid, bounds) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    // the least t uses every band (else a band could take rows from a costlier one)
    if !cut(hi, bounds) || bounds.len() != n {
        bounds.clear();
        bounds.extend((0..n).map(even));
    }
}

/// Runs `job(i, rows, band, scratch)` for the bands `first..` whose rows are `bounds`
/// (`out`: their rows of `w` items), halving with `rayon::join` inside a pool (its jobs live
/// on the stack: nothing is allocated per frame, unlike a scope's boxed spawns), in order
/// outside one.
fn run_group<F>(
    first: usize,
    bounds: &[Range<usize>],
    w: usize,
    out: &mut [i16],
    bands: &mut [SgmBand],
    speckle: &mut [SpeckleScratch],
    job: &F,
) where
    F: Fn(usize, &mut [i16], &mut SgmBand, &mut SpeckleScratch) + Sync,
{
    match (bounds, bands, speckle) {
        ([], ..) => {}
        ([_], [band, ..], [sp, ..]) => job(first, out, band, sp),
        (_, bands, speckle) => {
            let mid = bounds.len() / 2;
            let rows: usize = bounds[..mid].iter().map(ExactSizeIterator::len).sum();
            let (o1, o2) = out.split_at_mut(rows * w);
            let (b1, b2) = bands.split_at_mut(mid);
            let (s1, s2) = speckle.split_at_mut(mid);
            let (r1, r2) = bounds.split_at(mid);
            let mut left = move || run_group(first, r1, w, o1, b1, s1, job);
            let mut right = move || run_group(first + mid, r2, w, o2, b2, s2, job);
            if rayon::current_thread_index().is_some() {
                rayon::join(left, right);
            } else {
                left();
                right();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use params::SgmPaths;

    fn check(rows: Range<usize>, n: usize, overlap: usize, paths: SgmPaths) -> Vec<Range<usize>> {
        let mut b = Vec::new();
        balanced_bands(&rows, n, overlap, paths, &mut b);
        assert_eq!(b.len(), n);
        assert_eq!(b[0].start, rows.start);
        assert_eq!(b[n - 1].end, rows.end);
        for p in b.windows(2) {
            assert_eq!(p[0].end, p[1].start);
        }
        assert!(b.iter().all(|r| !r.is_empty()), "{b:?}");
        b
    }

    #[test]
    fn five_paths_give_the_top_band_the_rows_of_its_missing_context() {
        let b = check(0..370, 2, 64, SgmPaths::Paths5);
        // 4 a = 4 (370 − a) + 3 · 65 (the second band's context above: overlap and median row)
        assert!((b[0].len() as i64 - 209).abs() <= 1, "{b:?}");
        let b = check(0..480, 4, 64, SgmPaths::Paths5);
        let quarters: Vec<usize> = b
            .iter()
            .map(|r| 4 * r.len() + 3 * r.start.min(65))
            .collect();
        let (lo, hi) = (quarters.iter().min(), quarters.iter().max());
        assert!(
            hi.zip(lo).is_some_and(|(h, l)| h - l <= 8),
            "{b:?} {quarters:?}"
        );
        // eight paths and one band keep the even split
        assert_eq!(
            check(0..370, 2, 64, SgmPaths::Paths8),
            vec![0..185, 185..370]
        );
        assert_eq!(check(0..370, 1, 64, SgmPaths::Paths5), vec![0..370]);
    }

    #[test]
    fn every_band_keeps_a_row() {
        for (rows, n) in [(0..2, 2), (0..5, 5), (100..103, 3), (0..97, 8)] {
            for overlap in [0, 1, 16, 64, 4096] {
                check(rows.clone(), n, overlap, SgmPaths::Paths5);
            }
        }
    }
}
