//! AVX2 and SSE4.1 kernels; both produce the integers of [`super::scalar`] bit for
//! bit. SSE4.1 is a line-by-line vector form of it. AVX2 is reorganised for speed:
//! one fused pass over the lanes per column (vertical update 32 lanes at a time in
//! i8, costs, sums, winner-take-all), the runner-up from per-position minima
//! (no second pass), and the right-image winners by a diagonal pass over the row's
//! cost matrix (no lane shifting, no store-to-load dependency between columns).
//!
//! Safety contract of every function here: the caller checked the CPU feature and
//! the buffer sizes (`assert_buffers` of the kernel module), so all unaligned loads and stores
//! stay inside their slices.

use std::arch::x86_64::*;

use super::scalar;
use super::scratch::{KernelScratch, RowPair};
use crate::geometry::{Geometry, LANE_GROUP, NONE};

// The AVX2 vertical update takes new - old absolute differences in i8.
const _: () = assert!(2 * crate::params::PREFILTER_CAP_MAX as i32 <= i8::MAX as i32);

// ----------------------------------------------------------------------------- AVX2

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn absdiff16_avx2(lv: __m128i, p: *const u8) -> __m256i {
    // SAFETY: the caller passes a `p` with 16 readable bytes (this module's contract).
    unsafe {
        let rv = _mm_loadu_si128(p as *const __m128i);
        _mm256_cvtepu8_epi16(_mm_or_si128(_mm_subs_epu8(lv, rv), _mm_subs_epu8(rv, lv)))
    }
}

#[target_feature(enable = "avx2")]
pub(crate) unsafe fn add_row_avx2(g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    // SAFETY: `assert_buffers` checked that each right window (`right_base(c) + lanes`)
    // lies in `r`, each column's `lanes` sums in `hsad`, and that `lanes` is a multiple
    // of 16: every 16-lane load and store below stays inside its slice.
    unsafe {
        let lanes = g.lanes;
        let rad = g.radius as isize;
        let hp = hsad.as_mut_ptr();
        for c in -rad..g.width as isize + rad {
            let lv = _mm_set1_epi8(l[g.left_index(c)] as i8);
            let rp = r.as_ptr().add(g.right_base(c));
            let col = hp.add((c + rad) as usize * lanes);
            for o in (0..lanes).step_by(LANE_GROUP) {
                let h = _mm256_loadu_si256(col.add(o) as *const __m256i);
                let h = _mm256_add_epi16(h, absdiff16_avx2(lv, rp.add(o)));
                _mm256_storeu_si256(col.add(o) as *mut __m256i, h);
            }
        }
    }
}

/// Vertical update of column c; returns nothing, writes hsad.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn update_column_avx2(g: &Geometry, rows: &RowPair<'_>, c: isize, col: *mut u16) {
    // SAFETY: `col` points at column c's `lanes` sums and the caller's rows passed
    // `assert_buffers`, so the right windows at `right_base(c)` hold `lanes` bytes.
    unsafe {
        let li = g.left_index(c);
        let ln = _mm_set1_epi8(rows.lnew[li] as i8);
        let lo = _mm_set1_epi8(rows.lold[li] as i8);
        let base = g.right_base(c);
        let rn = rows.rnew.as_ptr().add(base);
        let ro = rows.rold.as_ptr().add(base);
        for o in (0..g.lanes).step_by(LANE_GROUP) {
            let h = _mm256_loadu_si256(col.add(o) as *const __m256i);
            let h = _mm256_sub_epi16(h, absdiff16_avx2(lo, ro.add(o)));
            let h = _mm256_add_epi16(h, absdiff16_avx2(ln, rn.add(o)));
            _mm256_storeu_si256(col.add(o) as *mut __m256i, h);
        }
    }
}

/// Smallest of 16 u16 lanes. Like [`pixel_avx2`], [`segment_body`] and [`winner_avx2`],
/// inlined into its caller, which enables AVX2 (and, for [`segment_avx512`], AVX-512).
#[inline(always)]
unsafe fn hmin_avx2(v: __m256i) -> u16 {
    // SAFETY: the caller enables AVX2 (this group's contract).
    unsafe {
        let m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
        _mm_extract_epi16(_mm_minpos_epu16(m), 0) as u16
    }
}

/// Pointers and constants of one row for [`pixel_avx2`].
struct RowPtrs {
    hsad: *mut u16,
    sums: *mut u16,
    costs: *mut u16,
    padmask: *const u16,
    lnew: *const u8,
    lold: *const u8,
    rnew: *const u8,
    rold: *const u8,
}

/// One output column x in a single pass over the lanes: vertical update of column
/// x + 2r, costs (stored in row x of the cost matrix), sums advanced and
/// winner-take-all (minimum, its first lane and the runner-up per lane position).
/// Returns, per lane position (lane mod 16): the minimum, the first lane reaching
/// it, and the second smallest value (with multiplicity). With `MASKED` (AVX-512 BW and
/// VL enabled by the caller) the first lane is kept by a compare mask and a masked move.
#[inline(always)]
unsafe fn pixel_avx2<const INTERIOR: bool, const LANES: usize, const MASKED: bool>(
    g: &Geometry,
    p: &RowPtrs,
    x: usize,
    regs: &mut SumRegs,
) -> (__m256i, __m256i, __m256i) {
    // SAFETY: x < width, so column x + 2r of `hsad` and row x + 1 of the cost matrix exist; every
    // group of 16 or 32 lanes read or written lies below `lanes` in buffers whose sizes
    // `match_row` asserted.
    unsafe {
        // LANES > 0: the lane count known at compile time (the loops unroll, the lane
        // counters fold, the sums stay in registers); interior columns take it only
        // without pad lanes (no mask), border columns with any lane count
        let lanes = if LANES > 0 { LANES } else { g.lanes };
        let rad = g.radius as isize;
        let c = x as isize + rad;
        let add = p.hsad.add((c + rad) as usize * lanes);
        let sub = p.hsad.add(x * lanes);
        let li = g.left_index(c);
        let ln = _mm_set1_epi8(*p.lnew.add(li) as i8);
        let lo = _mm_set1_epi8(*p.lold.add(li) as i8);
        let base = g.right_base(c);
        let rn = p.rnew.add(base);
        let ro = p.rold.add(base);
        let (kmin, kmax) = if INTERIOR { (0, 0) } else { g.lane_range(x) };
        let vkmin = _mm256_set1_epi16(kmin as i16);
        let vkmax = _mm256_set1_epi16(kmax as i16);
        let costs = p.costs.add((x + 1) * g.cost_stride());
        let step = _mm256_set1_epi16(LANE_GROUP as i16);
        let mut k = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let mut vmin = _mm256_set1_epi16(-1);
        let mut vmin2 = vmin;
        let mut vidx = _mm256_setzero_si256();
        // everything after the vertical update of one group of 16 lanes at `o`
        macro_rules! group {
            ($o:expr, $h:expr) => {{
                let o: usize = $o;
                let h: __m256i = $h;
                // LANES > 0: the running sums live in registers across the segment
                let old = if LANES > 0 {
                    regs[o / LANE_GROUP]
                } else {
                    _mm256_loadu_si256(p.sums.add(o) as *const __m256i)
                };
                let sv = _mm256_add_epi16(old, h);
                let mask = if INTERIOR && LANES > 0 {
                    _mm256_setzero_si256()
                } else if INTERIOR {
                    _mm256_loadu_si256(p.padmask.add(o) as *const __m256i)
                } else {
                    _mm256_or_si256(_mm256_cmpgt_epi16(vkmin, k), _mm256_cmpgt_epi16(k, vkmax))
                };
                let cv = _mm256_or_si256(sv, mask);
                _mm256_storeu_si256(costs.add(o) as *mut __m256i, cv);
                let next = _mm256_sub_epi16(sv, _mm256_loadu_si256(sub.add(o) as *const __m256i));
                if LANES > 0 {
                    regs[o / LANE_GROUP] = next;
                } else {
                    _mm256_storeu_si256(p.sums.add(o) as *mut __m256i, next);
                }
                let mn = _mm256_min_epu16(vmin, cv);
                vmin2 = _mm256_min_epu16(vmin2, _mm256_max_epu16(vmin, cv));
                // lanes grow along the loop: a strict improvement takes the (larger) new
                // lane, a tie keeps the earlier one (first lane on ties)
                if MASKED {
                    let better = _mm256_cmplt_epu16_mask(cv, vmin);
                    vidx = _mm256_mask_mov_epi16(vidx, better, k);
                } else {
                    let improved = _mm256_subs_epu16(k, _mm256_cmpeq_epi16(mn, vmin));
                    vidx = _mm256_max_epu16(vidx, improved);
                }
                vmin = mn;
                k = _mm256_add_epi16(k, step);
            }};
        }
        // vertical update, 32 lanes at a time: |L - R| <= 126 (2 x PREFILTER_CAP_MAX),
        // so new - old fits i8 and is widened once
        let ln32 = _mm256_set1_epi8(*p.lnew.add(li) as i8);
        let lo32 = _mm256_set1_epi8(*p.lold.add(li) as i8);
        let mut o = 0;
        while o + 2 * LANE_GROUP <= lanes {
            let vn = _mm256_loadu_si256(rn.add(o) as *const __m256i);
            let vo = _mm256_loadu_si256(ro.add(o) as *const __m256i);
            // both values <= 126: L - R is exact in i8, and so is its absolute value
            let an = _mm256_abs_epi8(_mm256_sub_epi8(ln32, vn));
            let ao = _mm256_abs_epi8(_mm256_sub_epi8(lo32, vo));
            let d = _mm256_sub_epi8(an, ao);
            let dlo = _mm256_cvtepi8_epi16(_mm256_castsi256_si128(d));
            let dhi = _mm256_cvtepi8_epi16(_mm256_extracti128_si256(d, 1));
            let h0 = _mm256_add_epi16(_mm256_loadu_si256(add.add(o) as *const __m256i), dlo);
            _mm256_storeu_si256(add.add(o) as *mut __m256i, h0);
            let h1 = _mm256_add_epi16(
                _mm256_loadu_si256(add.add(o + LANE_GROUP) as *const __m256i),
                dhi,
            );
            _mm256_storeu_si256(add.add(o + LANE_GROUP) as *mut __m256i, h1);
            group!(o, h0);
            group!(o + LANE_GROUP, h1);
            o += 2 * LANE_GROUP;
        }
        if o < lanes {
            // the last 16 lanes, the same way in 128-bit registers
            let vn = _mm_loadu_si128(rn.add(o) as *const __m128i);
            let vo = _mm_loadu_si128(ro.add(o) as *const __m128i);
            let an = _mm_abs_epi8(_mm_sub_epi8(ln, vn));
            let ao = _mm_abs_epi8(_mm_sub_epi8(lo, vo));
            let d = _mm256_cvtepi8_epi16(_mm_sub_epi8(an, ao));
            let h = _mm256_add_epi16(_mm256_loadu_si256(add.add(o) as *const __m256i), d);
            _mm256_storeu_si256(add.add(o) as *mut __m256i, h);
            group!(o, h);
        }
        // the lane counter of the last group is not needed
        let _ = k;
        (vmin, vidx, vmin2)
    }
}

#[target_feature(enable = "avx2")]
/// With `avx512` (the caller checked AVX-512 BW and VL) the right-image winners take 32
/// right pixels per step ([`right_winners_avx512`]) and the column segments run the AVX2
/// code built with AVX-512 ([`segment_avx512`]); everything else is AVX2.
pub(crate) unsafe fn match_row_avx2(
    g: &Geometry,
    rows: &RowPair<'_>,
    s: &mut KernelScratch,
    avx512: bool,
) {
    // SAFETY: `match_row` asserted the sizes of every buffer these pointers index (column sums,
    // box sums, cost matrix, the row outputs of `width` values), as the helpers require.
    unsafe {
        let lanes = g.lanes;
        let rad = g.radius as isize;
        let w = g.width;
        let hp = s.hsad.as_mut_ptr();

        s.sums.fill(0);
        let sums = s.sums.as_mut_ptr();
        for c in -rad..rad {
            let col = hp.add((c + rad) as usize * lanes);
            update_column_avx2(g, rows, c, col);
            for o in (0..lanes).step_by(LANE_GROUP) {
                let v = _mm256_add_epi16(
                    _mm256_loadu_si256(sums.add(o) as *const __m256i),
                    _mm256_loadu_si256(col.add(o) as *const __m256i),
                );
                _mm256_storeu_si256(sums.add(o) as *mut __m256i, v);
            }
        }
        let p = RowPtrs {
            hsad: hp,
            sums,
            costs: s.cmat.as_mut_ptr(),
            padmask: s.padmask.as_ptr(),
            lnew: rows.lnew.as_ptr(),
            lold: rows.lold.as_ptr(),
            rnew: rows.rnew.as_ptr(),
            rold: rows.rold.as_ptr(),
        };
        let out = WinnerPtrs {
            lanes,
            stride: g.cost_stride(),
            costs: s.cmat.as_ptr(),
            best: s.row.best.as_mut_ptr(),
            cost: s.row.cost.as_mut_ptr(),
            cost_dm1: s.row.cost_dm1.as_mut_ptr(),
            cost_dp1: s.row.cost_dp1.as_mut_ptr(),
            second: s.row.second.as_mut_ptr(),
        };
        // segments of constant (right search, interior) between these cuts
        let (xa, xb) = interior_columns(g);
        for (a, b) in [(0, xa), (xa, xb), (xb, w)] {
            if a >= b {
                continue;
            }
            let xs = a..b;
            if !g.is_interior(a) {
                match lanes {
                    16 => segment::<false, 16>(g, &p, &out, xs, avx512),
                    32 => segment::<false, 32>(g, &p, &out, xs, avx512),
                    48 => segment::<false, 48>(g, &p, &out, xs, avx512),
                    64 => segment::<false, 64>(g, &p, &out, xs, avx512),
                    80 => segment::<false, 80>(g, &p, &out, xs, avx512),
                    96 => segment::<false, 96>(g, &p, &out, xs, avx512),
                    128 => segment::<false, 128>(g, &p, &out, xs, avx512),
                    _ => segment::<false, 0>(g, &p, &out, xs, avx512),
                }
                continue;
            }
            match if lanes == g.range { lanes } else { 0 } {
                16 => segment::<true, 16>(g, &p, &out, xs, avx512),
                32 => segment::<true, 32>(g, &p, &out, xs, avx512),
                48 => segment::<true, 48>(g, &p, &out, xs, avx512),
                64 => segment::<true, 64>(g, &p, &out, xs, avx512),
                80 => segment::<true, 80>(g, &p, &out, xs, avx512),
                96 => segment::<true, 96>(g, &p, &out, xs, avx512),
                128 => segment::<true, 128>(g, &p, &out, xs, avx512),
                _ => segment::<true, 0>(g, &p, &out, xs, avx512),
            }
        }
        if avx512 {
            right_winners_avx512(g, &s.cmat, &mut s.row.right);
        } else {
            right_winners_avx2(g, &s.cmat, &mut s.row.right);
        }
    }
}

/// Right-image winners from the cost matrix: right pixel j is lane
/// k = j - x + min + lanes - 1 of column x, so 16 consecutive right pixels lie on
/// one unaligned load per column (out-of-range lanes read the NONE pad lanes).
/// Columns in increasing order with strict improvements: the earliest column
/// (the smallest disparity index t) wins ties, as in the scalar shift.
#[target_feature(enable = "avx2")]
unsafe fn right_winners_avx2(g: &Geometry, cmat: &[u16], right: &mut [u16]) {
    // SAFETY: every diagonal load reads 16 lanes of one row of `cmat` (rows 0..=width of
    // `cost_stride()` lanes, sized by `match_row`'s assert); lanes past a row's `lanes` are the
    // NONE pad group, so no read leaves the matrix.
    unsafe {
        let w = g.width as i64;
        let lanes = g.lanes as i64;
        let min = i64::from(g.min_disparity);
        let cols = g.right_columns() as i64;
        let stride = g.cost_stride() as i64;
        let cm = cmat.as_ptr();
        let none = _mm256_set1_epi16(-1);
        let one = _mm256_set1_epi16(1);
        let iota = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let mut buf = [NONE; LANE_GROUP];
        let group = LANE_GROUP as i64;
        let mut jb = 0i64;
        while jb < w {
            let x_lo = (jb + min).max(0);
            let x_hi = (jb + group - 1 + min + lanes).min(cols);
            let mut m = none;
            let mut idx = _mm256_setzero_si256();
            if x_lo < x_hi {
                // t of lane 0 at x_lo; grows by one per column
                let k0 = jb - x_lo + min + lanes - 1;
                let mut t = _mm256_sub_epi16(_mm256_set1_epi16((lanes - 1 - k0) as i16), iota);
                let mut ptr = cm.offset(((x_lo + 1) * stride + k0) as isize);
                for _ in x_lo..x_hi {
                    let c = _mm256_loadu_si256(ptr as *const __m256i);
                    let mn = _mm256_min_epu16(m, c);
                    let improved = _mm256_subs_epu16(t, _mm256_cmpeq_epi16(mn, m));
                    idx = _mm256_max_epu16(idx, improved);
                    m = mn;
                    t = _mm256_add_epi16(t, one);
                    ptr = ptr.offset(stride as isize - 1);
                }
            }
            // never improved (no finite cost): NONE
            let idx = _mm256_or_si256(idx, _mm256_cmpeq_epi16(m, none));
            _mm256_storeu_si256(buf.as_mut_ptr() as *mut __m256i, idx);
            let n = (w - jb).min(group) as usize;
            right[jb as usize..jb as usize + n].copy_from_slice(&buf[..n]);
            jb += group;
        }
    }
}

/// [`right_winners_avx2`] 32 right pixels at a time: the diagonal reads 32 lanes of a
/// row, which the two NONE groups past each row's lanes keep inside the matrix (lanes
/// below 0 read the previous row's pad). The strict improvement is a mask (`c < m`)
/// and the winner a masked move, so the result is the same integers.
#[target_feature(enable = "avx512f,avx512bw,avx2")]
unsafe fn right_winners_avx512(g: &Geometry, cmat: &[u16], right: &mut [u16]) {
    const GROUP: i64 = 2 * LANE_GROUP as i64;
    // SAFETY: as in `right_winners_avx2`: each load reads 32 lanes k0 + l - s of row x + 1
    // (x < right_columns() <= width), and -32 <= k0 + l - s < lanes + 32 = cost_stride(),
    // so every read lies in the matrix (rows 0..=width).
    unsafe {
        let w = g.width as i64;
        let lanes = g.lanes as i64;
        let min = i64::from(g.min_disparity);
        let cols = g.right_columns() as i64;
        let stride = g.cost_stride() as i64;
        let cm = cmat.as_ptr();
        let none = _mm512_set1_epi16(-1);
        let one = _mm512_set1_epi16(1);
        let iota = _mm512_set_epi16(
            31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10,
            9, 8, 7, 6, 5, 4, 3, 2, 1, 0,
        );
        let mut buf = [NONE; 2 * LANE_GROUP];
        let mut jb = 0i64;
        while jb < w {
            let x_lo = (jb + min).max(0);
            let x_hi = (jb + GROUP - 1 + min + lanes).min(cols);
            let mut m = none;
            let mut idx = _mm512_setzero_si512();
            if x_lo < x_hi {
                let k0 = jb - x_lo + min + lanes - 1;
                let mut t = _mm512_sub_epi16(_mm512_set1_epi16((lanes - 1 - k0) as i16), iota);
                let mut ptr = cm.offset(((x_lo + 1) * stride + k0) as isize);
                for _ in x_lo..x_hi {
                    let c = _mm512_loadu_si512(ptr as *const __m512i);
                    let better = _mm512_cmplt_epu16_mask(c, m);
                    m = _mm512_min_epu16(m, c);
                    idx = _mm512_mask_mov_epi16(idx, better, t);
                    t = _mm512_add_epi16(t, one);
                    ptr = ptr.offset(stride as isize - 1);
                }
            }
            // never improved (no finite cost): NONE
            let idx = _mm512_mask_mov_epi16(idx, _mm512_cmpeq_epi16_mask(m, none), none);
            _mm512_storeu_si512(buf.as_mut_ptr() as *mut __m512i, idx);
            let n = (w - jb).min(GROUP) as usize;
            right[jb as usize..jb as usize + n].copy_from_slice(&buf[..n]);
            jb += GROUP;
        }
    }
}

/// Columns [a, b) where only the pad lanes are invalid (`Geometry::is_interior`):
/// the right centre x - d stays inside the image for every searched d.
fn interior_columns(g: &Geometry) -> (usize, usize) {
    let w = g.width as i64;
    let min = i64::from(g.min_disparity);
    let a = (min + g.range as i64 - 1).clamp(0, w);
    let b = (w + min).clamp(a, w);
    (a as usize, b as usize)
}

/// Most lane groups of a constant-lane segment (128 lanes), whose running sums are held
/// in registers.
const MAX_REG_GROUPS: usize = 8;

/// The running sums of a constant-lane segment, one register per lane group.
type SumRegs = [__m256i; MAX_REG_GROUPS];

/// Per-pixel outputs of the kernel (raw pointers into `KernelScratch`).
struct WinnerPtrs {
    lanes: usize,
    /// Cost matrix and its row stride (row x + 1 holds column x).
    stride: usize,
    costs: *const u16,
    best: *mut u16,
    cost: *mut u16,
    cost_dm1: *mut u16,
    cost_dp1: *mut u16,
    second: *mut u16,
}

/// Columns `xs` with [`segment_avx512`] when `avx512` (the caller checked AVX-512 BW and
/// VL), else [`segment_avx2`].
#[inline(always)]
unsafe fn segment<const INTERIOR: bool, const LANES: usize>(
    g: &Geometry,
    p: &RowPtrs,
    out: &WinnerPtrs,
    xs: std::ops::Range<usize>,
    avx512: bool,
) {
    // SAFETY: the caller's contract, and its check of the instruction sets.
    unsafe {
        if avx512 {
            segment_avx512::<INTERIOR, LANES>(g, p, out, xs);
        } else {
            segment_avx2::<INTERIOR, LANES>(g, p, out, xs);
        }
    }
}

/// [`segment_body`] with AVX2.
#[target_feature(enable = "avx2")]
unsafe fn segment_avx2<const INTERIOR: bool, const LANES: usize>(
    g: &Geometry,
    p: &RowPtrs,
    out: &WinnerPtrs,
    xs: std::ops::Range<usize>,
) {
    // SAFETY: as `segment_body` requires; AVX2 is enabled here.
    unsafe { segment_body::<INTERIOR, LANES, false>(g, p, out, xs) }
}

/// [`segment_body`] with AVX-512 BW and VL enabled: the same 256-bit code with 32
/// registers and the masked first-lane update (the same integers).
#[target_feature(enable = "avx2,avx512f,avx512bw,avx512vl")]
unsafe fn segment_avx512<const INTERIOR: bool, const LANES: usize>(
    g: &Geometry,
    p: &RowPtrs,
    out: &WinnerPtrs,
    xs: std::ops::Range<usize>,
) {
    // SAFETY: as `segment_body` requires; the caller checked AVX-512 BW and VL.
    unsafe { segment_body::<INTERIOR, LANES, true>(g, p, out, xs) }
}

/// Columns `xs`, all interior or all not.
#[inline(always)]
unsafe fn segment_body<const INTERIOR: bool, const LANES: usize, const MASKED: bool>(
    g: &Geometry,
    p: &RowPtrs,
    out: &WinnerPtrs,
    xs: std::ops::Range<usize>,
) {
    // SAFETY: xs lies in 0..width and `p`, `out` point into the buffers `match_row_avx2` took them
    // from, as `pixel_avx2` and `winner_avx2` require.
    unsafe {
        // with LANES > 0 the sums stay in registers from the first column to the last
        let mut regs = [_mm256_setzero_si256(); MAX_REG_GROUPS];
        if LANES > 0 {
            for (i, r) in regs.iter_mut().enumerate().take(LANES / LANE_GROUP) {
                *r = _mm256_loadu_si256(p.sums.add(i * LANE_GROUP) as *const __m256i);
            }
        }
        // the winner of column x - 1 is extracted after the lane pass of column x: its
        // chain of horizontal minima then starts with its inputs ready and overlaps
        // column x + 1's lane pass (the columns are independent but for the sums)
        let mut prev: Option<(usize, (__m256i, __m256i, __m256i))> = None;
        for x in xs {
            let cur = pixel_avx2::<INTERIOR, LANES, MASKED>(g, p, x, &mut regs);
            if let Some((xp, (vmin, vidx, vmin2))) = prev {
                winner_avx2(xp, out, vmin, vidx, vmin2);
            }
            prev = Some((x, cur));
        }
        if let Some((xp, (vmin, vidx, vmin2))) = prev {
            winner_avx2(xp, out, vmin, vidx, vmin2);
        }
        if LANES > 0 {
            for (i, r) in regs.iter().enumerate().take(LANES / LANE_GROUP) {
                _mm256_storeu_si256(p.sums.add(i * LANE_GROUP) as *mut __m256i, *r);
            }
        }
    }
}

/// Winner, its neighbours and the runner-up from the per-position minima of
/// [`pixel_avx2`], without another pass over the costs: at each lane position at
/// most one lane is within one of the winner kb, so the runner-up there is the
/// position's second value when its first minimum is that lane, else its minimum.
#[inline(always)]
unsafe fn winner_avx2(x: usize, o: &WinnerPtrs, vmin: __m256i, vidx: __m256i, vmin2: __m256i) {
    // SAFETY: x < width indexes the row outputs (`width` values each) and row x + 1 of the cost
    // matrix; kb + 1 <= lanes lies in row x + 1's pad, kb - 1 >= -1 in row x's.
    unsafe {
        let lanes = o.lanes;
        let best = hmin_avx2(vmin);
        if best == NONE {
            for v in [o.best, o.cost, o.cost_dm1, o.cost_dp1, o.second] {
                *v.add(x) = NONE;
            }
            return;
        }
        let ones = _mm256_set1_epi16(-1);
        // smallest lane index among the lane positions holding the minimum
        let at_min = _mm256_cmpeq_epi16(vmin, _mm256_set1_epi16(best as i16));
        let kb = hmin_avx2(_mm256_or_si256(vidx, _mm256_xor_si256(at_min, ones)));
        // vidx in {kb - 1, kb, kb + 1} (u16, wrapping): vidx - (kb - 1) <= 2
        let rel = _mm256_sub_epi16(vidx, _mm256_set1_epi16(kb.wrapping_sub(1) as i16));
        let near = _mm256_cmpeq_epi16(_mm256_min_epu16(rel, _mm256_set1_epi16(2)), rel);
        // vmin2 >= vmin lane by lane, so the max picks vmin2 exactly where `near`
        let second = hmin_avx2(_mm256_max_epu16(vmin, _mm256_and_si256(vmin2, near)));
        let kb = usize::from(kb);
        let costs = o.costs.add((x + 1) * o.stride);
        *o.best.add(x) = (lanes - 1 - kb) as u16;
        *o.cost.add(x) = best;
        // no branches: lane `lanes` is the row's NONE pad, lane -1 the previous row's
        // (row 0 is all NONE)
        *o.cost_dm1.add(x) = *costs.add(kb + 1);
        *o.cost_dp1.add(x) = *costs.offset(kb as isize - 1);
        *o.second.add(x) = second;
    }
}

// --------------------------------------------------------------------------- SSE4.1

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn absdiff8x2_sse(lv: __m128i, p: *const u8) -> (__m128i, __m128i) {
    // SAFETY: the caller passes a `p` with 16 readable bytes (this module's contract).
    unsafe {
        let rv = _mm_loadu_si128(p as *const __m128i);
        let d = _mm_or_si128(_mm_subs_epu8(lv, rv), _mm_subs_epu8(rv, lv));
        let z = _mm_setzero_si128();
        (_mm_unpacklo_epi8(d, z), _mm_unpackhi_epi8(d, z))
    }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn ld(p: *const u16) -> __m128i {
    // SAFETY: the caller passes a `p` with 8 readable u16 (this module's contract).
    unsafe { _mm_loadu_si128(p as *const __m128i) }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn st(p: *mut u16, v: __m128i) {
    // SAFETY: the caller passes a `p` with 8 writable u16 (this module's contract).
    unsafe { _mm_storeu_si128(p as *mut __m128i, v) }
}

#[target_feature(enable = "sse4.1")]
pub(crate) unsafe fn add_row_sse41(g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    // SAFETY: as in `add_row_avx2`: `assert_buffers` checked the right windows, the column sums
    // and that `lanes` is a multiple of 16, so each 8-lane load and store stays inside.
    unsafe {
        let lanes = g.lanes;
        let rad = g.radius as isize;
        let hp = hsad.as_mut_ptr();
        for c in -rad..g.width as isize + rad {
            let lv = _mm_set1_epi8(l[g.left_index(c)] as i8);
            let rp = r.as_ptr().add(g.right_base(c));
            let col = hp.add((c + rad) as usize * lanes);
            for o in (0..lanes).step_by(LANE_GROUP) {
                let (a, b) = absdiff8x2_sse(lv, rp.add(o));
                st(col.add(o), _mm_add_epi16(ld(col.add(o)), a));
                st(col.add(o + 8), _mm_add_epi16(ld(col.add(o + 8)), b));
            }
        }
    }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn update_column_sse41(g: &Geometry, rows: &RowPair<'_>, c: isize, col: *mut u16) {
    // SAFETY: as in `update_column_avx2`: `col` points at column c's `lanes` sums, the right
    // windows at `right_base(c)` hold `lanes` bytes.
    unsafe {
        let li = g.left_index(c);
        let ln = _mm_set1_epi8(rows.lnew[li] as i8);
        let lo = _mm_set1_epi8(rows.lold[li] as i8);
        let base = g.right_base(c);
        let rn = rows.rnew.as_ptr().add(base);
        let ro = rows.rold.as_ptr().add(base);
        for o in (0..g.lanes).step_by(LANE_GROUP) {
            let (na, nb) = absdiff8x2_sse(ln, rn.add(o));
            let (oa, ob) = absdiff8x2_sse(lo, ro.add(o));
            st(
                col.add(o),
                _mm_add_epi16(_mm_sub_epi16(ld(col.add(o)), oa), na),
            );
            st(
                col.add(o + 8),
                _mm_add_epi16(_mm_sub_epi16(ld(col.add(o + 8)), ob), nb),
            );
        }
    }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn hmin_sse(v: __m128i) -> u16 {
    _mm_extract_epi16(_mm_minpos_epu16(v), 0) as u16
}

#[target_feature(enable = "sse4.1")]
pub(crate) unsafe fn match_row_sse41(g: &Geometry, rows: &RowPair<'_>, s: &mut KernelScratch) {
    // SAFETY: `match_row` asserted the sizes of the column sums, box sums, right minima
    // (`lanes` + 16) and row outputs; `costs`, `tvals` and `padmask` hold `lanes` values
    // (`KernelScratch::prepare`), so every 8-lane access at o < lanes stays inside.
    unsafe {
        const HALF: usize = 8;
        let lanes = g.lanes;
        let rad = g.radius as isize;
        let w = g.width;
        let hp = s.hsad.as_mut_ptr();
        let sums = s.sums.as_mut_ptr();
        let costs = s.costs.as_mut_ptr();
        let rmin = s.rmin.as_mut_ptr();
        let ridx = s.ridx.as_mut_ptr();
        let tvals = s.tvals.as_ptr();
        let padmask = s.padmask.as_ptr();
        let right_cols = g.right_columns();
        let ones = _mm_set1_epi16(-1);
        let iota = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);

        s.sums.fill(0);
        for c in -rad..rad {
            let col = hp.add((c + rad) as usize * lanes);
            update_column_sse41(g, rows, c, col);
            for o in (0..lanes).step_by(HALF) {
                st(sums.add(o), _mm_add_epi16(ld(sums.add(o)), ld(col.add(o))));
            }
        }
        s.rmin.fill(NONE);
        s.ridx.fill(NONE);
        s.row.right.fill(NONE);
        for x in 0..w {
            let c = x as isize + rad;
            let add = hp.add((c + rad) as usize * lanes);
            let sub = hp.add(x * lanes);
            update_column_sse41(g, rows, c, add);
            let interior = g.is_interior(x);
            let (kmin, kmax) = g.lane_range(x);
            let vkmin = _mm_set1_epi16(kmin as i16);
            let vkmax = _mm_set1_epi16(kmax as i16);
            let mut vmin = ones;
            for o in (0..lanes).step_by(HALF) {
                let sv = _mm_add_epi16(ld(sums.add(o)), ld(add.add(o)));
                let mask = if interior {
                    ld(padmask.add(o))
                } else {
                    let k = _mm_add_epi16(iota, _mm_set1_epi16(o as i16));
                    _mm_or_si128(_mm_cmpgt_epi16(vkmin, k), _mm_cmpgt_epi16(k, vkmax))
                };
                let cv = _mm_or_si128(sv, mask);
                st(costs.add(o), cv);
                st(sums.add(o), _mm_sub_epi16(sv, ld(sub.add(o))));
                vmin = _mm_min_epu16(vmin, cv);
            }
            let best = hmin_sse(vmin);
            let mut kb = usize::MAX;
            if best != NONE {
                let vb = _mm_set1_epi16(best as i16);
                for o in (0..lanes).step_by(HALF) {
                    let m = _mm_movemask_epi8(_mm_cmpeq_epi16(ld(costs.add(o)), vb)) as u32;
                    if m != 0 {
                        kb = o + (m.trailing_zeros() / 2) as usize;
                        break;
                    }
                }
            }
            if kb == usize::MAX {
                scalar::store_winner(x, s, lanes, kb, best);
            } else {
                let lo = kb as i16 - 2;
                let hi = kb as i16 + 2;
                let mut vmin2 = ones;
                for o in (0..lanes).step_by(HALF) {
                    let mut cv = ld(costs.add(o));
                    if o + HALF > kb.saturating_sub(1) && o <= kb + 1 {
                        let k = _mm_add_epi16(iota, _mm_set1_epi16(o as i16));
                        let ex = _mm_and_si128(
                            _mm_cmpgt_epi16(k, _mm_set1_epi16(lo)),
                            _mm_cmpgt_epi16(_mm_set1_epi16(hi), k),
                        );
                        cv = _mm_or_si128(cv, ex);
                    }
                    vmin2 = _mm_min_epu16(vmin2, cv);
                }
                let row = &mut s.row;
                row.best[x] = (lanes - 1 - kb) as u16;
                row.cost[x] = best;
                row.cost_dm1[x] = if kb + 1 < lanes {
                    *costs.add(kb + 1)
                } else {
                    NONE
                };
                row.cost_dp1[x] = if kb > 0 { *costs.add(kb - 1) } else { NONE };
                row.second[x] = hmin_sse(vmin2);
            }
            if x >= right_cols {
                continue;
            }
            for o in (0..lanes).step_by(HALF) {
                let m = _mm_alignr_epi8(ld(rmin.add(o + HALF)), ld(rmin.add(o)), 2);
                let i = _mm_alignr_epi8(ld(ridx.add(o + HALF)), ld(ridx.add(o)), 2);
                let cv = ld(costs.add(o));
                let mn = _mm_min_epu16(m, cv);
                let keep = _mm_cmpeq_epi16(mn, m);
                st(rmin.add(o), mn);
                st(ridx.add(o), _mm_blendv_epi8(ld(tvals.add(o)), i, keep));
            }
            let j = g.right_of_lane0(x);
            if (0..w as isize).contains(&j) {
                s.row.right[j as usize] = *ridx;
            }
        }
        scalar::flush_right(g, s);
    }
}
