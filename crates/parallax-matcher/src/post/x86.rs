//! [`finish_row_avx2`]: [`super::finish_row_scalar`] eight columns at a time (i32 lanes),
//! giving the same codes bit for bit. The scalar path interleaves the tests, the
//! left-right claims and the sub-pixel step column by column; here they are passes
//! over the row:
//!
//! 1. `cand[x]`: the winner where [`super::pixel`]'s texture and uniqueness tests pass, else -1
//!    (the rival test of the full check reads it at other columns, so it comes first);
//! 2. the border columns (scalar) and the rest (vector, the right image's winners
//!    gathered): each column's code and the right pixel it claims;
//! 3. the claims in increasing x (scalar: later claims depend on earlier ones), the
//!    cheapest first claim winning as in the scalar path;
//! 4. the claims' left-right test on every valid code (vector, gathered).
//!
//! Safety contract: the caller checked AVX2 support; every index is checked by the
//! asserts at the top of [`finish_row_avx2`] and the loop bounds (`x + LANES <= end`).

use std::arch::x86_64::*;

use super::{
    pixel, right_confirms, right_pixel, subpixel_branch_free, unique, LrScratch, PostParams,
    BORDER_UNIQUENESS_FACTOR, DIV100_MAGIC, DIV100_SHIFT,
};
use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};
use crate::geometry::{Geometry, RowCosts, NONE};
use crate::params::Subpixel;

/// Columns per vector step.
const LANES: usize = 8;
/// log2 of [`SUBPIXEL_SCALE`]: codes are shifted, not multiplied or divided.
const SHIFT: i32 = SUBPIXEL_SCALE.trailing_zeros() as i32;
const _: () = assert!(1 << SHIFT == SUBPIXEL_SCALE);

/// [`super::finish_row`] with AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn finish_row_avx2(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    lr: &mut LrScratch,
    out: &mut [i16],
) {
    let w = g.width;
    for v in [
        &row.best,
        &row.cost,
        &row.cost_dm1,
        &row.cost_dp1,
        &row.second,
        &row.right,
    ] {
        assert!(v.len() >= w);
    }
    assert!(texture.len() >= w && out.len() >= w);
    assert!(w < i32::MAX as usize / 2);
    if lr.cand.len() != w + 1 || lr.target.len() != w {
        lr.prepare(w);
    }
    let check_lr = p.lr_max_diff >= 0;
    let x_end = w.saturating_sub(g.radius);
    let x_begin = g.radius.min(x_end);
    let x_mid = g.border_end().clamp(x_begin, x_end);
    let none = w as u32;

    // SAFETY (all blocks below): AVX2 is enabled on this function; the helpers'
    // indexing contract holds by the asserts above.
    unsafe { candidates(p, row, texture, &mut lr.cand[..w]) };
    if p.full_lr {
        unsafe { widen(&row.right[..w], &mut lr.right[..w]) };
    }

    out[..x_begin].fill(INVALID_CODE);
    out[x_end..w].fill(INVALID_CODE);
    let border = out.iter_mut().zip(lr.target.iter_mut()).enumerate();
    for (x, (o, target)) in border.take(x_mid).skip(x_begin) {
        (*o, *target) = match u16::try_from(lr.cand[x]) {
            Ok(t)
                if !(g.right_window_touches_edge(x, usize::from(t))
                    || !right_confirms(g, p, row, x, t)
                    || !unique(row, x, BORDER_UNIQUENESS_FACTOR * p.uniqueness_ratio)) =>
            {
                (code_of(g, p, row, x, t), claim_target(g, x, t))
            }
            _ => (INVALID_CODE, none),
        };
    }
    let mut x = x_mid;
    while x + LANES <= x_end {
        unsafe { interior8(g, p, row, lr, x, out) };
        x += LANES;
    }
    let tail = out.iter_mut().zip(lr.target.iter_mut()).enumerate();
    for (x, (o, target)) in tail.take(x_end).skip(x) {
        (*o, *target) = match u16::try_from(lr.cand[x]) {
            Ok(t) if interior_accepts(g, p, &lr.cand, &lr.right, x, t) => {
                (code_of(g, p, row, x, t), claim_target(g, x, t))
            }
            _ => (INVALID_CODE, none),
        };
    }
    if !check_lr {
        return;
    }
    lr.claim_cost.fill(NONE);
    lr.claim_index.fill(i32::from(NONE));
    let (cost, index) = (&mut lr.claim_cost[..=w], &mut lr.claim_index[..=w]);
    let cols = x_begin..x_end;
    let claims = lr.target[cols.clone()].iter().zip(&row.cost[cols.clone()]);
    for ((&j, &c), &t) in claims.zip(&row.best[cols]) {
        // j <= w: the spare slot takes the columns that claim nothing
        let j = j as usize;
        if c < cost[j] {
            cost[j] = c;
            index[j] = i32::from(t);
        }
    }
    let mut x = x_begin;
    while x + LANES <= x_end {
        unsafe { claims_check8(g, p, &lr.claim_index[..w], x, out) };
        x += LANES;
    }
    for (x, o) in out.iter_mut().enumerate().take(x_end).skip(x) {
        if *o != INVALID_CODE && claims_fail(g, p, &lr.claim_index[..w], x, *o) {
            *o = INVALID_CODE;
        }
    }
}

/// The code of an accepted column with winner t (the scalar `accept` without its claim).
#[inline(always)]
fn code_of(g: &Geometry, p: &PostParams, row: &RowCosts, x: usize, t: u16) -> i16 {
    let off = subpixel_branch_free(
        p.subpixel == Subpixel::Parabola,
        row.cost_dm1[x],
        row.cost[x],
        row.cost_dp1[x],
    );
    ((g.min_disparity + i32::from(t)) * SUBPIXEL_SCALE + off) as i16
}

/// The right pixel an accepted column claims, `width` where it lies outside the image.
#[inline(always)]
fn claim_target(g: &Geometry, x: usize, t: u16) -> u32 {
    match usize::try_from(right_pixel(g, x, t)) {
        Ok(j) if j < g.width => j as u32,
        _ => g.width as u32,
    }
}

/// The scalar path's interior rule for a column with candidate t, on the buffers of
/// this path (`cand` for [`pixel`], `right` as i32).
fn interior_accepts(
    g: &Geometry,
    p: &PostParams,
    cand: &[i32],
    right: &[i32],
    x: usize,
    t: u16,
) -> bool {
    if !p.full_lr {
        return true;
    }
    let w = g.width as i64;
    let j = right_pixel(g, x, t);
    if !(0..w).contains(&j) {
        return true;
    }
    let tr = right[j as usize];
    if tr == i32::from(NONE) || (tr - i32::from(t)).abs() <= p.lr_max_diff {
        return true;
    }
    // the rival: a confident left pixel whose winner is the right winner
    let r = j + i64::from(g.min_disparity) + i64::from(tr);
    if !(0..w).contains(&r) {
        return false;
    }
    let t2 = cand[r as usize];
    !(t2 >= 0 && (t2 - tr).abs() <= p.lr_max_diff)
}

/// Whether the claims' left-right test removes valid code `o` at column x.
fn claims_fail(g: &Geometry, p: &PostParams, index: &[i32], x: usize, o: i16) -> bool {
    let d8 = i32::from(o);
    let lo = d8.div_euclid(SUBPIXEL_SCALE);
    let hi = (d8 + SUBPIXEL_SCALE - 1).div_euclid(SUBPIXEL_SCALE);
    let fails = |d: i32| {
        let j = x as i64 - i64::from(d);
        match usize::try_from(j).ok().and_then(|j| index.get(j)) {
            Some(&tr) if tr != i32::from(NONE) => (tr + g.min_disparity - d).abs() > p.lr_max_diff,
            _ => false,
        }
    };
    fails(lo) && fails(hi)
}

/// u16 -> i32 of 8 values at `p`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn ld16(p: *const u16) -> __m256i {
    // SAFETY: the caller passes 8 readable u16.
    unsafe { _mm256_cvtepu16_epi32(_mm_loadu_si128(p as *const __m128i)) }
}

/// The low 16 bits of each i32 lane, stored at `p` (8 values).
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn st16(p: *mut i16, v: __m256i) {
    let low = _mm256_setr_epi8(
        0, 1, 4, 5, 8, 9, 12, 13, -1, -1, -1, -1, -1, -1, -1, -1, 0, 1, 4, 5, 8, 9, 12, 13, -1, -1,
        -1, -1, -1, -1, -1, -1,
    );
    let packed = _mm256_permute4x64_epi64(_mm256_shuffle_epi8(v, low), 0b1000);
    // SAFETY: the caller passes 8 writable i16.
    unsafe { _mm_storeu_si128(p as *mut __m128i, _mm256_castsi256_si128(packed)) }
}

/// Unsigned a > b of i32 lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn gtu(a: __m256i, b: __m256i) -> __m256i {
    let sign = _mm256_set1_epi32(i32::MIN);
    _mm256_cmpgt_epi32(_mm256_xor_si256(a, sign), _mm256_xor_si256(b, sign))
}

/// `lo <= v < hi` of i32 lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn within(v: __m256i, lo: __m256i, hi: __m256i) -> __m256i {
    _mm256_andnot_si256(_mm256_cmpgt_epi32(lo, v), _mm256_cmpgt_epi32(hi, v))
}

/// `cand[x]` = the winner where [`pixel`]'s tests pass, else -1 (same u32 wrapping
/// arithmetic as the scalar tests).
#[target_feature(enable = "avx2")]
unsafe fn candidates(p: &PostParams, row: &RowCosts, texture: &[u16], cand: &mut [i32]) {
    let w = cand.len();
    let ratio = _mm256_set1_epi32(p.uniqueness_ratio as i32);
    let thr = _mm256_set1_epi32(p.texture_threshold as i32);
    // floor(v / 100) = (v * DIV100_MAGIC) >> DIV100_SHIFT for every u32 v
    let magic = _mm256_set1_epi32(DIV100_MAGIC as i32);
    let none = _mm256_set1_epi32(i32::from(NONE));
    let mut x = 0;
    while x + LANES <= w {
        // SAFETY: x + 8 <= w and every row buffer holds w values (asserted by the caller).
        unsafe {
            let t = ld16(row.best.as_ptr().add(x));
            let c0 = ld16(row.cost.as_ptr().add(x));
            let s2 = ld16(row.second.as_ptr().add(x));
            let tex = ld16(texture.as_ptr().add(x));
            let prod = _mm256_mullo_epi32(c0, ratio);
            let even = _mm256_srli_epi64(_mm256_mul_epu32(prod, magic), DIV100_SHIFT);
            let odd = _mm256_srli_epi64(
                _mm256_mul_epu32(_mm256_srli_epi64(prod, 32), magic),
                DIV100_SHIFT,
            );
            let q = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0b1010_1010);
            let lim = _mm256_add_epi32(c0, q);
            let bad = _mm256_or_si256(
                _mm256_or_si256(_mm256_cmpeq_epi32(t, none), gtu(thr, tex)),
                _mm256_xor_si256(
                    _mm256_and_si256(gtu(s2, c0), gtu(s2, lim)),
                    _mm256_set1_epi32(-1),
                ),
            );
            // t where good, -1 where bad
            let c = _mm256_or_si256(t, bad);
            _mm256_storeu_si256(cand.as_mut_ptr().add(x) as *mut __m256i, c);
        }
        x += LANES;
    }
    for (x, c) in cand.iter_mut().enumerate().skip(x) {
        *c = pixel(p, row, texture, x).map_or(-1, i32::from);
    }
}

/// u16 -> i32 of a whole row.
#[target_feature(enable = "avx2")]
unsafe fn widen(src: &[u16], dst: &mut [i32]) {
    let n = src.len().min(dst.len());
    let mut x = 0;
    while x + LANES <= n {
        // SAFETY: x + 8 <= n, inside both slices.
        unsafe {
            let v = ld16(src.as_ptr().add(x));
            _mm256_storeu_si256(dst.as_mut_ptr().add(x) as *mut __m256i, v);
        }
        x += LANES;
    }
    for (d, &s) in dst[x..n].iter_mut().zip(&src[x..n]) {
        *d = i32::from(s);
    }
}

/// Columns x..x + 8 of the interior: codes into `out`, claimed right pixels into
/// `lr.target`.
#[target_feature(enable = "avx2")]
unsafe fn interior8(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    lr: &mut LrScratch,
    x: usize,
    out: &mut [i16],
) {
    // SAFETY: x + 8 <= width: every load and store below reads or writes 8 values of a
    // row buffer of `width` values; the gathers read only lanes whose index was checked
    // to lie in 0..width (masked) from buffers of `width` values.
    unsafe {
        let w = g.width as i32;
        let wv = _mm256_set1_epi32(w);
        let minus1 = _mm256_set1_epi32(-1);
        let none = _mm256_set1_epi32(i32::from(NONE));
        let min = _mm256_set1_epi32(g.min_disparity);
        let lrmax = _mm256_set1_epi32(p.lr_max_diff);
        let xs = _mm256_add_epi32(
            _mm256_set1_epi32(x as i32),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let cand = _mm256_loadu_si256(lr.cand.as_ptr().add(x) as *const __m256i);
        let mut accepted = _mm256_cmpgt_epi32(cand, minus1);
        // right pixel j = x - min - t
        let j = _mm256_sub_epi32(_mm256_sub_epi32(xs, min), cand);
        let j_in = _mm256_and_si256(accepted, within(j, _mm256_setzero_si256(), wv));
        if p.full_lr {
            let tr = _mm256_mask_i32gather_epi32::<4>(none, lr.right.as_ptr(), j, j_in);
            let has = _mm256_andnot_si256(_mm256_cmpeq_epi32(tr, none), j_in);
            let disagree = _mm256_and_si256(
                has,
                _mm256_cmpgt_epi32(_mm256_abs_epi32(_mm256_sub_epi32(tr, cand)), lrmax),
            );
            // the rival r = j + min + tr: confident with winner within lrmax of tr
            let r = _mm256_add_epi32(_mm256_add_epi32(j, min), tr);
            let r_in = _mm256_and_si256(disagree, within(r, _mm256_setzero_si256(), wv));
            // (disagreements are rare: most steps gather nothing)
            let t2 = if _mm256_testz_si256(r_in, r_in) != 0 {
                minus1
            } else {
                _mm256_mask_i32gather_epi32::<4>(minus1, lr.cand.as_ptr(), r, r_in)
            };
            let rival_in = _mm256_andnot_si256(
                _mm256_cmpgt_epi32(_mm256_abs_epi32(_mm256_sub_epi32(t2, tr)), lrmax),
                _mm256_cmpgt_epi32(t2, minus1),
            );
            // rejected: disagrees, and the rival is confident (or lies outside the image)
            let rival = _mm256_or_si256(_mm256_andnot_si256(r_in, disagree), rival_in);
            accepted = _mm256_andnot_si256(_mm256_and_si256(disagree, rival), accepted);
        }
        // sub-pixel offset (`subpixel_branch_free`)
        let cm = ld16(row.cost_dm1.as_ptr().add(x));
        let c0 = ld16(row.cost.as_ptr().add(x));
        let cp = ld16(row.cost_dp1.as_ptr().add(x));
        let missing = _mm256_or_si256(_mm256_cmpeq_epi32(cm, none), _mm256_cmpeq_epi32(cp, none));
        let half_den = if p.subpixel == Subpixel::Parabola {
            _mm256_sub_epi32(_mm256_add_epi32(cm, cp), _mm256_add_epi32(c0, c0))
        } else {
            _mm256_sub_epi32(_mm256_max_epi32(cm, cp), c0)
        };
        let den = _mm256_add_epi32(half_den, half_den);
        let ok = _mm256_andnot_si256(missing, _mm256_cmpgt_epi32(den, _mm256_setzero_si256()));
        let num = _mm256_slli_epi32(_mm256_sub_epi32(cm, cp), SHIFT);
        let abs2 = _mm256_abs_epi32(num);
        let big = _mm256_add_epi32(_mm256_add_epi32(abs2, abs2), den);
        // |q| = #{m in 1..=4 : big >= 2 m den} = 4 - #{m : 2 m den > big}
        let d2 = _mm256_add_epi32(den, den);
        let d4 = _mm256_add_epi32(d2, d2);
        let d6 = _mm256_add_epi32(d4, d2);
        let d8 = _mm256_add_epi32(d4, d4);
        let mut mag = _mm256_set1_epi32(SUBPIXEL_SCALE / 2);
        for dm in [d2, d4, d6, d8] {
            mag = _mm256_add_epi32(mag, _mm256_cmpgt_epi32(dm, big));
        }
        let off = _mm256_and_si256(ok, _mm256_sign_epi32(mag, num));
        let code = _mm256_add_epi32(_mm256_slli_epi32(_mm256_add_epi32(min, cand), SHIFT), off);
        let invalid = _mm256_set1_epi32(i32::from(INVALID_CODE));
        st16(
            out.as_mut_ptr().add(x),
            _mm256_blendv_epi8(invalid, code, accepted),
        );
        let target = _mm256_blendv_epi8(wv, j, _mm256_and_si256(accepted, j_in));
        _mm256_storeu_si256(lr.target.as_mut_ptr().add(x) as *mut __m256i, target);
    }
}

/// The claims' left-right test ([`claims_fail`]) on columns x..x + 8 of `out`.
#[target_feature(enable = "avx2")]
unsafe fn claims_check8(g: &Geometry, p: &PostParams, index: &[i32], x: usize, out: &mut [i16]) {
    // SAFETY: x + 8 <= width = index.len(): the load and store touch 8 values of `out`;
    // the gathers read only lanes whose index lies in 0..width (masked).
    unsafe {
        let wv = _mm256_set1_epi32(index.len() as i32);
        let min = _mm256_set1_epi32(g.min_disparity);
        let lrmax = _mm256_set1_epi32(p.lr_max_diff);
        let invalid = _mm256_set1_epi32(i32::from(INVALID_CODE));
        let xs = _mm256_add_epi32(
            _mm256_set1_epi32(x as i32),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let o = out.as_mut_ptr().add(x);
        let code = _mm256_cvtepi16_epi32(_mm_loadu_si128(o as *const __m128i));
        let valid = _mm256_xor_si256(_mm256_cmpeq_epi32(code, invalid), _mm256_set1_epi32(-1));
        let lo = _mm256_srai_epi32(code, SHIFT);
        let hi = _mm256_srai_epi32(
            _mm256_add_epi32(code, _mm256_set1_epi32(SUBPIXEL_SCALE - 1)),
            SHIFT,
        );
        let c = ClaimsCheck {
            xs,
            valid,
            width: wv,
            min,
            lrmax,
            index: index.as_ptr(),
        };
        let kill = _mm256_and_si256(c.fails(lo), c.fails(hi));
        st16(o, _mm256_blendv_epi8(code, invalid, kill));
    }
}

/// One vector step of [`claims_check8`].
struct ClaimsCheck {
    xs: __m256i,
    valid: __m256i,
    width: __m256i,
    min: __m256i,
    lrmax: __m256i,
    /// The claims' disparity indices, `width` values.
    index: *const i32,
}

impl ClaimsCheck {
    /// Lanes whose claimed right pixel x - d exists and disagrees with d.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn fails(&self, d: __m256i) -> __m256i {
        let none = _mm256_set1_epi32(i32::from(NONE));
        let j = _mm256_sub_epi32(self.xs, d);
        let j_in = _mm256_and_si256(self.valid, within(j, _mm256_setzero_si256(), self.width));
        // SAFETY: only lanes with 0 <= j < width are read, from `width` values.
        let tr = unsafe { _mm256_mask_i32gather_epi32::<4>(none, self.index, j, j_in) };
        let far = _mm256_cmpgt_epi32(
            _mm256_abs_epi32(_mm256_sub_epi32(_mm256_add_epi32(tr, self.min), d)),
            self.lrmax,
        );
        _mm256_andnot_si256(_mm256_cmpeq_epi32(tr, none), _mm256_and_si256(j_in, far))
    }
}
