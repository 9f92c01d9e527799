//! The bands of a frame: how many (threads, memory bound), their context rows, running them
//! on the pool (one scratch per worker), the median with one row more on each side, and the
//! speckle filter per band and across the seams.

use std::ops::Range;

use parallax_image::GrayImage;
use rayon::prelude::*;

use super::band::{BandSpec, SgmBand};
use super::edge_cleanup::{cleanup_row, EdgeCleanup};
use super::median;
use super::params::{self, padded_lanes};
use super::wta::WtaParams;
use super::SemiGlobalMatcher;
use crate::codes::INVALID_CODE;
use crate::error::MatchError;
use crate::speckle::{self, OpenEdges, SpeckleScratch};
use crate::split::{band_chunks_mut, par_band_chunks_mut, row_band};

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
        self.bands
            .resize_with(workers.min(n_bands), SgmBand::default);
        self.band_speckle
            .resize_with(workers.min(n_bands), SpeckleScratch::default);
        let Self {
            pool,
            bands,
            band_speckle,
            speckle: seam_scratch,
            fixed,
            ..
        } = self;
        let out = &mut fixed[..rows.len() * w];
        let band_rows = |i: usize| {
            let r = row_band(rows.len(), n_bands, i);
            rows.start + r.start..rows.start + r.end
        };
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
        if n_bands <= workers {
            // one band per worker (the usual case): the chunks straight from the split,
            // nothing allocated
            match pool {
                Some(pool) => pool.install(|| {
                    par_band_chunks_mut(out, w, n_bands)
                        .zip(bands.par_iter_mut().zip(band_speckle.par_iter_mut()))
                        .enumerate()
                        .for_each(|(i, (chunk, (band, sp)))| job(i, chunk, band, sp))
                }),
                None => band_chunks_mut(out, w, n_bands)
                    .zip(bands.iter_mut().zip(band_speckle.iter_mut()))
                    .enumerate()
                    .for_each(|(i, (chunk, (band, sp)))| job(i, chunk, band, sp)),
            }
        } else {
            // memory strips: bands in groups of `workers`, each group on the pool with one
            // scratch per worker
            let mut chunks: Vec<&mut [i16]> = band_chunks_mut(out, w, n_bands).collect();
            for (g, group) in chunks.chunks_mut(workers).enumerate() {
                let run_group = |(k, (chunk, (band, sp))): (
                    usize,
                    (&mut &mut [i16], (&mut SgmBand, &mut SpeckleScratch)),
                )| { job(g * workers + k, chunk, band, sp) };
                match pool {
                    Some(pool) => pool.install(|| {
                        group
                            .par_iter_mut()
                            .zip(bands.par_iter_mut().zip(band_speckle.par_iter_mut()))
                            .enumerate()
                            .for_each(run_group)
                    }),
                    None => group
                        .iter_mut()
                        .zip(bands.iter_mut().zip(band_speckle.iter_mut()))
                        .enumerate()
                        .for_each(run_group),
                }
            }
        }
        if speckle_size > 0 && n_bands > 1 {
            let seams = (1..n_bands).map(|i| row_band(rows.len(), n_bands, i).start);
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
