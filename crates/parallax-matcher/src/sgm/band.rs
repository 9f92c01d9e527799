//! One band of rows through semi-global matching: census of its context rows, the
//! top-down pass (five paths), for eight paths the bottom-up pass (three more) over the
//! band's stored sums, then the per-row decision. Every buffer is kept between frames.

use std::ops::Range;

use parallax_image::GrayImage;

use super::aggregate::{Horizontal, RowCtx};
use super::buffers::{Aligned, PathRow};
use super::cost::{CostInputs, CostScratch};
use super::kernels;
use super::params::SgmPaths;
use super::wta::WtaParams;
use crate::simd::Simd;

/// What a band needs from the matcher's parameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BandSpec {
    pub simd: Simd,
    pub paths: SgmPaths,
    pub census_radius: (usize, usize),
    pub p1: u8,
    pub p2_by_step: [u8; 256],
    /// Whether `p2_by_step` varies (else the passes need no image).
    pub p2_adaptive: bool,
    /// Weight of the gradient term in sixteenths (0 = census only), and its cap.
    pub grad_weight: u8,
    pub grad_cap: u8,
    pub wta: WtaParams,
}

/// Where a row pass reads the sums of the paths before it and writes its own.
#[derive(Clone, Copy)]
enum Sums {
    /// Five paths in one pass: none before; out to the row's sums, for its decision.
    Fresh,
    /// Eight paths, top-down pass (five paths): out to row `k` of the volume.
    IntoVolume(usize),
    /// Eight paths, bottom-up pass (three more): row `k` of the volume in, the row's sums out.
    FromVolume(usize),
}

/// A band's buffers.
#[derive(Default)]
pub(crate) struct SgmBand {
    census_l: Vec<u64>,
    census_r: Vec<u64>,
    grad_l: Vec<u8>,
    /// The left image's context rows, box-filtered (the intensity-adapted P2).
    smooth: Vec<u8>,
    smooth_columns: Vec<u32>,
    grad_r: Vec<u8>,
    prefilter: crate::prefilter::PrefilterScratch,
    pad: Vec<u8>,
    plane: Vec<u8>,
    cost: Aligned,
    cost_scratch: CostScratch,
    sums: Vec<u16>,
    volume: Vec<u16>,
    prev: [PathRow; 3],
    cur: [PathRow; 3],
    lr: Aligned,
    zero: Aligned,
    right_best: Vec<u32>,
    /// The median filter's copy of the band.
    pub(crate) median_scratch: Vec<i16>,
    /// The band's rows and one more on each side, before the median.
    pub(crate) decided: Vec<i16>,
    /// The edge cleanup's copy of a row.
    pub(crate) edge_scratch: Vec<i16>,
    shape: Option<(usize, usize)>,
}

impl SgmBand {
    pub(crate) fn bytes(&self) -> usize {
        8 * (self.census_l.capacity() + self.census_r.capacity())
            + self.grad_l.capacity()
            + self.grad_r.capacity()
            + self.smooth.capacity()
            + 4 * self.smooth_columns.capacity()
            + self.pad.capacity()
            + self.plane.capacity()
            + self.cost.bytes()
            + self.cost_scratch.bytes()
            + 2 * (self.sums.capacity() + self.volume.capacity())
            + self
                .prev
                .iter()
                .chain(&self.cur)
                .map(PathRow::bytes)
                .sum::<usize>()
            + self.lr.bytes()
            + self.zero.bytes()
            + 4 * self.right_best.capacity()
            + 2 * (self.median_scratch.capacity()
                + self.decided.capacity()
                + self.edge_scratch.capacity())
    }

    fn prepare(&mut self, width: usize, dp: usize) {
        if self.shape == Some((width, dp)) {
            return;
        }
        for r in self.prev.iter_mut().chain(self.cur.iter_mut()) {
            r.prepare(width, dp);
        }
        self.sums = vec![0; width * dp];
        self.lr.resize(4 * dp, 0);
        self.zero.resize(dp, 0);
        self.shape = Some((width, dp));
    }

    /// Disparity codes of image rows `out_rows` (inside `context`) into `out`
    /// (`out_rows.len() * width`), with the paths started at the context's edges.
    pub(crate) fn run(
        &mut self,
        spec: &BandSpec,
        left: &GrayImage,
        right: &GrayImage,
        context: Range<usize>,
        out_rows: Range<usize>,
        out: &mut [i16],
    ) {
        let w = left.width();
        let dp = spec.wta.dp;
        self.prepare(w, dp);
        // five paths need no context below the band
        let context = match spec.paths {
            SgmPaths::Paths5 => context.start..out_rows.end,
            SgmPaths::Paths8 => context,
        };
        let n = context.len();
        self.census_l.resize(n * w, 0);
        self.census_r.resize(n * w, 0);
        let (rad, simd) = (spec.census_radius, spec.simd);
        kernels::census(
            simd,
            left,
            context.clone(),
            rad,
            &mut self.census_l,
            &mut self.pad,
            &mut self.plane,
        );
        kernels::census(
            simd,
            right,
            context.clone(),
            rad,
            &mut self.census_r,
            &mut self.pad,
            &mut self.plane,
        );
        if spec.grad_weight > 0 {
            self.gradients(spec, left, right, context.clone());
        }
        let eight = spec.paths == SgmPaths::Paths8;
        let row_len = w * dp;
        if eight {
            self.volume.resize(n * row_len, 0);
        }
        // eight paths keep every row's costs for the bottom-up pass; five need one row
        self.cost.ensure(if eight { n * row_len } else { row_len });
        let decide = |band: &mut Self, k: usize, out: &mut [i16]| {
            let y_img = context.start + k;
            if out_rows.contains(&y_img) {
                let o = (y_img - out_rows.start) * w;
                let o = &mut out[o..o + w];
                kernels::decide_row(spec.simd, &spec.wta, &band.sums, o, &mut band.right_best);
            }
        };
        // the intensity-adapted P2 reads a smoothed left image: sensor noise alone must
        // not lower P2 (taken out of `self` for the passes, which borrow it mutably)
        let mut smooth = std::mem::take(&mut self.smooth);
        if spec.p2_adaptive {
            box_rows(
                left,
                context.clone(),
                SMOOTH_RADIUS,
                &mut smooth,
                &mut self.smooth_columns,
            );
        } else {
            // with a constant P2 every intensity step gives the same penalty: the rows only
            // need to exist, so no fill per frame
            smooth.resize(n * w, 0);
        }
        let image = |k: usize| &smooth[k * w..(k + 1) * w];
        for k in 0..n {
            let at = if eight { k * row_len } else { 0 };
            self.fill_cost(spec, k, w, dp, at);
            let above = image(k.saturating_sub(1));
            if eight {
                self.pass_row(spec, w, at, k > 0, Sums::IntoVolume(k), image(k), above);
            } else {
                self.pass_row(spec, w, at, k > 0, Sums::Fresh, image(k), above);
                decide(self, k, out);
            }
        }
        if eight {
            for k in (0..n).rev() {
                let below = image((k + 1).min(n - 1));
                let sums = Sums::FromVolume(k);
                self.pass_row(spec, w, k * row_len, k + 1 < n, sums, image(k), below);
                decide(self, k, out);
            }
        }
        self.smooth = smooth;
    }

    /// One row of the path passes over the costs at `cost_at`, continuing the paths of the
    /// previous row when `has_prev` (else they start here), the sums as `sums` says.
    #[allow(clippy::too_many_arguments)]
    fn pass_row(
        &mut self,
        spec: &BandSpec,
        w: usize,
        cost_at: usize,
        has_prev: bool,
        sums: Sums,
        image: &[u8],
        image_prev: &[u8],
    ) {
        let dp = spec.wta.dp;
        let row_len = w * dp;
        let Self {
            prev,
            cur,
            lr,
            zero,
            cost,
            sums: row_sums,
            volume,
            ..
        } = self;
        let ctx = RowCtx {
            width: w,
            dp,
            p1: spec.p1,
            p2_by_step: &spec.p2_by_step,
            p2_constant: !spec.p2_adaptive,
            image,
            image_prev,
            cost: &cost.as_slice()[cost_at..cost_at + row_len],
            zero: zero.as_slice(),
        };
        let (s_in, s_out, horizontal): (Option<&[u16]>, &mut [u16], _) = match sums {
            Sums::Fresh => (None, row_sums, Horizontal::BothDirections),
            Sums::IntoVolume(k) => (
                None,
                &mut volume[k * row_len..(k + 1) * row_len],
                Horizontal::BothDirections,
            ),
            Sums::FromVolume(k) => (
                Some(&volume[k * row_len..(k + 1) * row_len]),
                row_sums,
                Horizontal::Vertical,
            ),
        };
        let [a, b, c] = &*prev;
        let [x, y, z] = cur;
        let p = has_prev.then_some([a, b, c]);
        kernels::row_pass(
            spec.simd,
            &ctx,
            p,
            [x, y, z],
            lr.as_mut_slice(),
            s_in,
            s_out,
            horizontal,
        );
        std::mem::swap(prev, cur);
    }

    /// x-Sobel responses (capped, as StereoSGBM's prefilter) of the context rows.
    fn gradients(
        &mut self,
        spec: &BandSpec,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) {
        let w = left.width();
        let pf = crate::prefilter::PrefilterSpec {
            kind: crate::Prefilter::Xsobel,
            size: 9,
            cap: spec.grad_cap,
            pad: 0,
            simd: spec.simd,
        };
        for (img, out) in [(left, &mut self.grad_l), (right, &mut self.grad_r)] {
            out.resize(rows.len() * w, 0);
            for (k, y) in rows.clone().enumerate() {
                crate::prefilter::prefilter_row(
                    &pf,
                    img,
                    y,
                    &mut out[k * w..(k + 1) * w],
                    &mut self.prefilter,
                );
            }
        }
    }

    /// The costs of context row `k` into `self.cost` from offset `at`.
    fn fill_cost(&mut self, spec: &BandSpec, k: usize, w: usize, dp: usize, at: usize) {
        fn row(v: &[u8], on: bool, k: usize, w: usize) -> &[u8] {
            if on {
                &v[k * w..(k + 1) * w]
            } else {
                &v[..0]
            }
        }
        let on = spec.grad_weight > 0;
        let inputs = CostInputs {
            census_l: &self.census_l[k * w..(k + 1) * w],
            census_r: &self.census_r[k * w..(k + 1) * w],
            grad_l: row(&self.grad_l, on, k, w),
            grad_r: row(&self.grad_r, on, k, w),
            grad_weight: spec.grad_weight,
        };
        let out = &mut self.cost.as_mut_slice()[at..at + w * dp];
        let (min_d, range) = (spec.wta.min_d, spec.wta.range);
        kernels::cost_row(
            spec.simd,
            &inputs,
            min_d,
            range,
            dp,
            out,
            &mut self.cost_scratch,
        );
    }
}

/// Radius of the box filter before the intensity steps of the adapted P2.
const SMOOTH_RADIUS: usize = 1;

/// (2r+1)² box mean (rounded; borders replicated) of image rows `rows` into `out`
/// (`rows.len() * width`); `col` is scratch.
fn box_rows(img: &GrayImage, rows: Range<usize>, r: usize, out: &mut Vec<u8>, col: &mut Vec<u32>) {
    let (w, h) = (img.width(), img.height());
    let (r, n) = (r as i64, ((2 * r + 1) * (2 * r + 1)) as u32);
    out.resize(rows.len() * w, 0);
    col.resize(w, 0);
    for (k, y) in rows.enumerate() {
        col.fill(0);
        for dy in -r..=r {
            let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
            for (c, &v) in col.iter_mut().zip(img.row(yy)) {
                *c += u32::from(v);
            }
        }
        let at = |x: i64| col[x.clamp(0, w as i64 - 1) as usize];
        for (x, o) in out[k * w..(k + 1) * w].iter_mut().enumerate() {
            let x = x as i64;
            let sum: u32 = (-r..=r).map(|dx| at(x + dx)).sum();
            *o = ((sum + n / 2) / n) as u8;
        }
    }
}
