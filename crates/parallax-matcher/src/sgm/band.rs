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
    /// The top-down pass (five paths): none before; out to the row's sums, for its
    /// decision (five paths) or the volume (eight).
    Fresh,
    /// Eight paths, bottom-up pass (three more): row `k` of the volume in, the row's sums out.
    FromVolume(usize),
}

/// A band's inputs to the passes: the census, gradients and smoothed image of its context
/// rows.
#[derive(Default)]
struct BandInputs {
    census_l: Vec<u64>,
    census_r: Vec<u64>,
    grad_l: Vec<u8>,
    grad_r: Vec<u8>,
    /// The left image's context rows, box-filtered (the intensity-adapted P2).
    smooth: Vec<u8>,
    smooth_columns: Vec<u32>,
    prefilter: crate::prefilter::PrefilterScratch,
    pad: Vec<u8>,
    plane: Vec<u8>,
    width: usize,
}

/// One thread's buffers of the passes and the decision.
#[derive(Default)]
struct PassScratch {
    /// One row's costs.
    cost: Aligned,
    /// Every context row's costs (eight paths: the bottom-up pass reads them).
    cost_volume: Aligned,
    cost_scratch: CostScratch,
    sums: Vec<u16>,
    volume: Vec<u16>,
    prev: [PathRow; 3],
    cur: [PathRow; 3],
    lr: Aligned,
    zero: Aligned,
    right_best: Vec<u32>,
    shape: Option<(usize, usize)>,
}

/// A band's buffers.
#[derive(Default)]
pub(crate) struct SgmBand {
    inputs: BandInputs,
    pass: PassScratch,
    /// The median filter's copy of the band.
    pub(crate) median_scratch: Vec<i16>,
    /// The band's rows and one more on each side, before the median.
    pub(crate) decided: Vec<i16>,
    /// The edge cleanup's copy of a row.
    pub(crate) edge_scratch: Vec<i16>,
}

impl BandInputs {
    fn bytes(&self) -> usize {
        8 * (self.census_l.capacity() + self.census_r.capacity())
            + self.grad_l.capacity()
            + self.grad_r.capacity()
            + self.smooth.capacity()
            + 4 * self.smooth_columns.capacity()
            + self.pad.capacity()
            + self.plane.capacity()
    }

    /// Census, gradients and (adapted P2) the smoothed left image of the context rows.
    fn fill(&mut self, spec: &BandSpec, left: &GrayImage, right: &GrayImage, rows: Range<usize>) {
        let (w, n) = (left.width(), rows.len());
        self.width = w;
        self.census_l.resize(n * w, 0);
        self.census_r.resize(n * w, 0);
        let (rad, simd) = (spec.census_radius, spec.simd);
        for (img, out) in [(left, &mut self.census_l), (right, &mut self.census_r)] {
            kernels::census(
                simd,
                img,
                rows.clone(),
                rad,
                out,
                &mut self.pad,
                &mut self.plane,
            );
        }
        if spec.grad_weight > 0 {
            self.gradients(spec, left, right, rows.clone());
        }
        // the intensity-adapted P2 reads a smoothed left image: sensor noise alone must
        // not lower P2
        if spec.p2_adaptive {
            box_rows(
                left,
                rows,
                SMOOTH_RADIUS,
                &mut self.smooth,
                &mut self.smooth_columns,
            );
        } else {
            // with a constant P2 every intensity step gives the same penalty: the rows only
            // need to exist, so no fill per frame
            self.smooth.resize(n * w, 0);
        }
    }

    /// The smoothed image of context row `k`.
    fn image(&self, k: usize) -> &[u8] {
        &self.smooth[k * self.width..(k + 1) * self.width]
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
}

impl PassScratch {
    fn bytes(&self) -> usize {
        self.cost.bytes()
            + self.cost_volume.bytes()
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

    /// The costs of context row `k` into the row buffer (`into_volume` false) or into row
    /// k of the cost volume.
    fn fill_cost(
        &mut self,
        spec: &BandSpec,
        inputs: &BandInputs,
        k: usize,
        dp: usize,
        into_volume: bool,
    ) {
        let w = inputs.width;
        fn row(v: &[u8], on: bool, k: usize, w: usize) -> &[u8] {
            if on {
                &v[k * w..(k + 1) * w]
            } else {
                &v[..0]
            }
        }
        let on = spec.grad_weight > 0;
        let costs = CostInputs {
            census_l: &inputs.census_l[k * w..(k + 1) * w],
            census_r: &inputs.census_r[k * w..(k + 1) * w],
            grad_l: row(&inputs.grad_l, on, k, w),
            grad_r: row(&inputs.grad_r, on, k, w),
            grad_weight: spec.grad_weight,
        };
        let out = if into_volume {
            &mut self.cost_volume.as_mut_slice()[k * w * dp..(k + 1) * w * dp]
        } else {
            &mut self.cost.as_mut_slice()[..w * dp]
        };
        let (min_d, range) = (spec.wta.min_d, spec.wta.range);
        kernels::cost_row(
            spec.simd,
            &costs,
            min_d,
            range,
            dp,
            out,
            &mut self.cost_scratch,
        );
    }

    /// The top-down pass over context rows `0..n`: five paths into the row's sums with a
    /// decision per row (`decide`), or (eight paths) into the volume, every row's costs
    /// kept for the bottom-up pass.
    fn top_down(
        &mut self,
        spec: &BandSpec,
        inputs: &BandInputs,
        n: usize,
        mut decide: impl FnMut(&mut Self, usize),
    ) {
        let (w, dp) = (inputs.width, spec.wta.dp);
        let row_len = w * dp;
        // eight paths keep every row's costs and sums for the bottom-up pass
        let eight = spec.paths == SgmPaths::Paths8;
        if eight {
            self.volume.resize(n * row_len, 0);
            self.cost_volume.ensure(n * row_len);
        } else {
            self.cost.ensure(row_len);
        }
        for k in 0..n {
            self.fill_cost(spec, inputs, k, dp, eight);
            let (image, above) = (inputs.image(k), inputs.image(k.saturating_sub(1)));
            let costs = eight.then_some(k);
            self.pass_row(spec, w, costs, k > 0, Sums::Fresh, image, above);
            if eight {
                // streamed out of the cache, so the passes' rows stay (Art: 4 % faster than
                // plain stores)
                let rows = k * row_len..(k + 1) * row_len;
                stream_copy(spec.simd, &self.sums, &mut self.volume[rows]);
            } else {
                decide(self, k);
            }
        }
    }

    /// The bottom-up pass of eight paths over context rows `n − 1..=0`, on the costs and
    /// the volume of [`Self::top_down`], deciding each row.
    fn bottom_up(
        &mut self,
        spec: &BandSpec,
        inputs: &BandInputs,
        n: usize,
        mut decide: impl FnMut(&mut Self, usize),
    ) {
        for k in (0..n).rev() {
            let (image, below) = (inputs.image(k), inputs.image((k + 1).min(n - 1)));
            let sums = Sums::FromVolume(k);
            self.pass_row(spec, inputs.width, Some(k), k + 1 < n, sums, image, below);
            decide(self, k);
        }
    }

    /// One row of the path passes over the costs of the row buffer (`cost_row` None) or
    /// of row k of the cost volume (`Some(k)`), continuing the paths of the previous row
    /// when `has_prev` (else they start here), the sums as `sums` says.
    #[allow(clippy::too_many_arguments)]
    fn pass_row(
        &mut self,
        spec: &BandSpec,
        w: usize,
        cost_row: Option<usize>,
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
            cost_volume,
            sums: row_sums,
            volume,
            ..
        } = self;
        let cost = match cost_row {
            None => &cost.as_slice()[..row_len],
            Some(k) => &cost_volume.as_slice()[k * row_len..(k + 1) * row_len],
        };
        let ctx = RowCtx {
            width: w,
            dp,
            p1: spec.p1,
            p2_by_step: &spec.p2_by_step,
            p2_constant: !spec.p2_adaptive,
            image,
            image_prev,
            cost,
            zero: zero.as_slice(),
        };
        let (s_in, s_out, horizontal): (Option<&[u16]>, &mut [u16], _) = match sums {
            Sums::Fresh => (None, row_sums, Horizontal::BothDirections),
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
}

impl SgmBand {
    pub(crate) fn bytes(&self) -> usize {
        self.inputs.bytes()
            + self.pass.bytes()
            + 2 * (self.median_scratch.capacity()
                + self.decided.capacity()
                + self.edge_scratch.capacity())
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
        // five paths need no context below the band
        let context = match spec.paths {
            SgmPaths::Paths5 => context.start..out_rows.end,
            SgmPaths::Paths8 => context,
        };
        let n = context.len();
        self.inputs.fill(spec, left, right, context.clone());
        self.pass.prepare(w, dp);
        let Self { inputs, pass, .. } = self;
        let inputs = &*inputs;
        let wta = &spec.wta;
        // the output row of context row k, if it is one
        let out_row = |k: usize| {
            let y = context.start + k;
            out_rows.contains(&y).then(|| y - out_rows.start)
        };
        let decide = |pass: &mut PassScratch, k: usize| {
            if let Some(r) = out_row(k) {
                let o = &mut out[r * w..(r + 1) * w];
                kernels::decide_row(spec.simd, wta, &pass.sums, o, &mut pass.right_best);
            }
        };
        match spec.paths {
            SgmPaths::Paths5 => pass.top_down(spec, inputs, n, decide),
            SgmPaths::Paths8 => {
                pass.top_down(spec, inputs, n, |_, _| {});
                pass.bottom_up(spec, inputs, n, decide);
            }
        }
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

/// Copies `src` into `dst` (same length), with non-temporal stores when the matcher runs
/// AVX-512: a volume row is read back only after the whole pass, so its stores need no read
/// for ownership and should not evict the rows the pass is working on.
fn stream_copy(simd: Simd, src: &[u16], dst: &mut [u16]) {
    assert_eq!(src.len(), dst.len());
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx512 {
        let n = std::mem::size_of_val(dst);
        // SAFETY: the matcher checked that this CPU runs AVX-512; both slices hold n bytes
        // of u16, and they do not overlap (one is borrowed mutably).
        unsafe { stream_copy_avx512(src.as_ptr().cast(), dst.as_mut_ptr().cast(), n) };
        return;
    }
    let _ = simd;
    dst.copy_from_slice(src);
}

/// # Safety
/// AVX-512 F; `src` readable and `dst` writable for `n` bytes, not overlapping.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn stream_copy_avx512(src: *const u8, dst: *mut u8, n: usize) {
    use std::arch::x86_64::*;
    // plain copies up to dst's first 64-byte boundary and after its last
    let head = dst.align_offset(64).min(n);
    let body = (n - head) / 64 * 64;
    // SAFETY: every access is inside the n bytes; the streamed stores are 64-byte aligned.
    unsafe {
        std::ptr::copy_nonoverlapping(src, dst, head);
        for i in (head..head + body).step_by(64) {
            let v = _mm512_loadu_si512(src.add(i) as *const __m512i);
            _mm512_stream_si512(dst.add(i) as *mut __m512i, v);
        }
        _mm_sfence();
        let done = head + body;
        std::ptr::copy_nonoverlapping(src.add(done), dst.add(done), n - done);
    }
}

#[cfg(test)]
mod tests {
    use super::stream_copy;
    use crate::simd::Simd;

    #[test]
    fn a_streamed_copy_is_a_copy_at_any_offset_and_length() {
        let src: Vec<u16> = (0..3000u16).map(|i| i.wrapping_mul(7919)).collect();
        for offset in [0, 1, 5, 31, 32, 33] {
            for len in [0, 1, 31, 32, 33, 64, 999, 2900] {
                for simd in [Simd::Scalar, Simd::Avx2, Simd::Avx512] {
                    if !simd.is_supported() {
                        continue;
                    }
                    let mut dst = vec![0u16; offset + len + 40];
                    stream_copy(simd, &src[..len], &mut dst[offset..offset + len]);
                    assert_eq!(&dst[offset..offset + len], &src[..len], "{offset} {len}");
                    let rest = dst[..offset].iter().chain(&dst[offset + len..]);
                    assert!(rest.into_iter().all(|&v| v == 0));
                }
            }
        }
    }
}
