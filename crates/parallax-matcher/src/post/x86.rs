//! [`finish_row_avx2`]: [`super::finish_row_scalar`] eight columns at a time (i32 lanes),
//! giving the same codes bit for bit. The scalar path interleaves the tests, the
//! left-right claims and the sub-pixel step column by column; here they are passes
//! over the row:
//!
//! 1. `cand[x]`: the winner where [`super::pixel`]'s texture and uniqueness tests pass, else -1
//!    (the rival test of the full check reads it at other columns, so it comes first);
//! 2. the border columns, then the rest (the right image's winners gathered): each
//!    column's code, the right pixel it claims and its claim `cost << 16 | x`;
//! 3. the claims in increasing x: the smallest claim on a right pixel wins, which is
//!    the scalar path's rule (the cheapest, the first on ties); serial, as claims
//!    collide, but one load, min and store a column;
//! 4. the claims' test on every valid code (gathered): the claimant of right pixel
//!    x - d has disparity x_c - (x - d), so it disagrees with d by |x_c - x|.
//!
//! Safety contract: the caller checked AVX2 support; every index is checked by the
//! asserts at the top of [`finish_row_avx2`] and the loop bounds (`x + LANES <= end`).

use std::arch::x86_64::*;

use super::{
    code_of, pixel, right_confirms, right_pixel, unique, LrScratch, PostParams,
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
    if lr.cand.len() != w || lr.claims.len() != w + SPARE_CLAIMS {
        lr.prepare(w);
    }
    let check_lr = p.lr_max_diff >= 0;
    let x_end = w.saturating_sub(g.radius);
    let x_begin = g.radius.min(x_end);
    let x_mid = g.border_end().clamp(x_begin, x_end);

    // SAFETY (all blocks below): AVX2 is enabled on this function; the helpers'
    // indexing contract holds by the asserts above and the loop bounds.
    unsafe { candidates(p, row, texture, &mut lr.cand[..w]) };
    if check_lr {
        unsafe { widen(&row.right[..w], &mut lr.right[..w]) };
    }
    out[..x_begin].fill(INVALID_CODE);
    out[x_end..w].fill(INVALID_CODE);
    for (border, cols) in [(true, x_begin..x_mid), (false, x_mid..x_end)] {
        let mut x = cols.start;
        while x + LANES <= cols.end {
            unsafe {
                if border {
                    columns8::<true>(g, p, row, lr, x, out);
                } else {
                    columns8::<false>(g, p, row, lr, x, out);
                }
            }
            x += LANES;
        }
        for (x, o) in out.iter_mut().enumerate().take(cols.end).skip(x) {
            let (code, target, key) = column(g, p, row, lr, x, border);
            (*o, lr.target[x], lr.key[x]) = (code, target, key);
        }
    }
    if !check_lr {
        return;
    }
    let claims = &mut lr.claims[..w + SPARE_CLAIMS];
    claims.fill(u32::MAX);
    let cols = x_begin..x_end;
    for (x, (&j, &k)) in cols
        .clone()
        .zip(lr.target[cols.clone()].iter().zip(&lr.key[cols]))
    {
        // j <= w: the columns that claim nothing go to spare slots, a different one for
        // each of SPARE_CLAIMS neighbours, so that they do not wait on each other's
        // store (one slot made a chain of store-to-load forwards)
        let j = j as usize;
        let j = if j < w { j } else { w + x % SPARE_CLAIMS };
        claims[j] = claims[j].min(k);
    }
    let claims = &lr.claims[..w];
    let mut x = x_begin;
    while x + LANES <= x_end {
        unsafe { claims_check8(p, claims, x, out) };
        x += LANES;
    }
    for (x, o) in out.iter_mut().enumerate().take(x_end).skip(x) {
        if *o != INVALID_CODE && claims_fail(p, claims, x, *o) {
            *o = INVALID_CODE;
        }
    }
}

/// Widest row of the vector path: a claim holds its column in 16 bits.
pub(super) const MAX_WIDTH: usize = 1 << 16;

/// Spare slots past the row's `width` claims (see [`LrScratch`]).
pub(super) const SPARE_CLAIMS: usize = 8;

/// No claim (and no column: the spare slot).
const NO_CLAIM: u32 = u32::MAX;

/// Code, claimed right pixel and claim of column x (the scalar form of [`columns8`]).
fn column(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    lr: &LrScratch,
    x: usize,
    border: bool,
) -> (i16, u32, u32) {
    let w = g.width;
    let rejected = (INVALID_CODE, w as u32, NO_CLAIM);
    let Ok(t) = u16::try_from(lr.cand[x]) else {
        return rejected;
    };
    let accepted = if border {
        !(g.right_window_touches_edge(x, usize::from(t))
            || !right_confirms(g, p, row, x, t)
            || !unique(row, x, BORDER_UNIQUENESS_FACTOR * p.uniqueness_ratio))
    } else {
        interior_accepts(g, p, &lr.cand, &lr.right, x, t)
    };
    if !accepted {
        return rejected;
    }
    let code = code_of(g, p, row, x, t);
    match usize::try_from(right_pixel(g, x, t)) {
        Ok(j) if j < w => (code, j as u32, u32::from(row.cost[x]) << 16 | x as u32),
        _ => (code, w as u32, NO_CLAIM),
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

/// Whether the claims' left-right test removes valid code `o` at column x: the claims
/// on both integer disparities around it exist and disagree by more than `lr_max_diff`.
fn claims_fail(p: &PostParams, claims: &[u32], x: usize, o: i16) -> bool {
    let d8 = i32::from(o);
    let lo = d8.div_euclid(SUBPIXEL_SCALE);
    let hi = (d8 + SUBPIXEL_SCALE - 1).div_euclid(SUBPIXEL_SCALE);
    let fails = |d: i32| {
        let j = x as i64 - i64::from(d);
        match usize::try_from(j).ok().and_then(|j| claims.get(j)) {
            Some(&c) if c != NO_CLAIM => {
                (i64::from(c & 0xFFFF) - x as i64).abs() > i64::from(p.lr_max_diff)
            }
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
    let thr = _mm256_set1_epi32(p.texture_threshold as i32);
    let none = _mm256_set1_epi32(i32::from(NONE));
    let mut x = 0;
    while x + LANES <= w {
        // SAFETY: x + 8 <= w and every row buffer holds w values (asserted by the caller).
        unsafe {
            let t = ld16(row.best.as_ptr().add(x));
            let c0 = ld16(row.cost.as_ptr().add(x));
            let s2 = ld16(row.second.as_ptr().add(x));
            let tex = ld16(texture.as_ptr().add(x));
            let bad = _mm256_or_si256(
                _mm256_or_si256(_mm256_cmpeq_epi32(t, none), gtu(thr, tex)),
                _mm256_xor_si256(unique8(c0, s2, p.uniqueness_ratio), _mm256_set1_epi32(-1)),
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

/// The uniqueness test of [`super::unique`] with `ratio` on u32 lanes (same wrapping
/// arithmetic): the runner-up `s2` costs more than c0 + c0 * ratio / 100.
#[target_feature(enable = "avx2")]
#[inline]
fn unique8(c0: __m256i, s2: __m256i, ratio: u32) -> __m256i {
    // floor(v / 100) = (v * DIV100_MAGIC) >> DIV100_SHIFT for every u32 v
    let magic = _mm256_set1_epi32(DIV100_MAGIC as i32);
    let prod = _mm256_mullo_epi32(c0, _mm256_set1_epi32(ratio as i32));
    let even = _mm256_srli_epi64(_mm256_mul_epu32(prod, magic), DIV100_SHIFT);
    let odd = _mm256_srli_epi64(
        _mm256_mul_epu32(_mm256_srli_epi64(prod, 32), magic),
        DIV100_SHIFT,
    );
    let q = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0b1010_1010);
    let lim = _mm256_add_epi32(c0, q);
    _mm256_and_si256(gtu(s2, c0), gtu(s2, lim))
}

/// Columns x..x + 8, all in the border (`BORDER`) or all not: codes into `out`,
/// claimed right pixels and claims into `lr.target` and `lr.key`.
#[target_feature(enable = "avx2")]
unsafe fn columns8<const BORDER: bool>(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    lr: &mut LrScratch,
    x: usize,
    out: &mut [i16],
) {
    // SAFETY: x + 8 <= width: every load and store below reads or writes 8 values of a
    // buffer of `width` values or more; the gathers read only lanes whose index was
    // checked to lie in 0..width (masked) from buffers of `width` values.
    unsafe {
        let w = g.width as i32;
        let wv = _mm256_set1_epi32(w);
        let zero = _mm256_setzero_si256();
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
        let cm = ld16(row.cost_dm1.as_ptr().add(x));
        let c0 = ld16(row.cost.as_ptr().add(x));
        let cp = ld16(row.cost_dp1.as_ptr().add(x));
        // right pixel j = x - min - t
        let j = _mm256_sub_epi32(_mm256_sub_epi32(xs, min), cand);
        let j_in = _mm256_and_si256(accepted, within(j, zero, wv));
        if BORDER {
            // the right window must not touch the left edge (j > radius), the right
            // image's winner must be t itself, the runner-up clearly worse
            let clear = _mm256_cmpgt_epi32(j, _mm256_set1_epi32(g.radius as i32));
            accepted = _mm256_and_si256(accepted, clear);
            if p.lr_max_diff >= 0 {
                let tr = _mm256_mask_i32gather_epi32::<4>(none, lr.right.as_ptr(), j, j_in);
                let confirmed = _mm256_and_si256(j_in, _mm256_cmpeq_epi32(tr, cand));
                accepted = _mm256_and_si256(accepted, confirmed);
            }
            let s2 = ld16(row.second.as_ptr().add(x));
            let ratio = BORDER_UNIQUENESS_FACTOR.wrapping_mul(p.uniqueness_ratio);
            accepted = _mm256_and_si256(accepted, unique8(c0, s2, ratio));
        } else if p.full_lr {
            let tr = _mm256_mask_i32gather_epi32::<4>(none, lr.right.as_ptr(), j, j_in);
            let has = _mm256_andnot_si256(_mm256_cmpeq_epi32(tr, none), j_in);
            let disagree = _mm256_and_si256(
                has,
                _mm256_cmpgt_epi32(_mm256_abs_epi32(_mm256_sub_epi32(tr, cand)), lrmax),
            );
            // the rival r = j + min + tr: confident with winner within lrmax of tr
            let r = _mm256_add_epi32(_mm256_add_epi32(j, min), tr);
            let r_in = _mm256_and_si256(disagree, within(r, zero, wv));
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
        let missing = _mm256_or_si256(_mm256_cmpeq_epi32(cm, none), _mm256_cmpeq_epi32(cp, none));
        let half_den = if p.subpixel == Subpixel::Parabola {
            _mm256_sub_epi32(_mm256_add_epi32(cm, cp), _mm256_add_epi32(c0, c0))
        } else {
            _mm256_sub_epi32(_mm256_max_epi32(cm, cp), c0)
        };
        let den = _mm256_add_epi32(half_den, half_den);
        let ok = _mm256_andnot_si256(missing, _mm256_cmpgt_epi32(den, zero));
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
        let claims = _mm256_and_si256(accepted, j_in);
        let target = _mm256_blendv_epi8(wv, j, claims);
        let key = _mm256_or_si256(_mm256_slli_epi32(c0, 16), xs);
        let key = _mm256_blendv_epi8(minus1, key, claims);
        _mm256_storeu_si256(lr.target.as_mut_ptr().add(x) as *mut __m256i, target);
        _mm256_storeu_si256(lr.key.as_mut_ptr().add(x) as *mut __m256i, key);
    }
}

/// The claims' test ([`claims_fail`]) on columns x..x + 8 of `out`.
#[target_feature(enable = "avx2")]
unsafe fn claims_check8(p: &PostParams, claims: &[u32], x: usize, out: &mut [i16]) {
    // SAFETY: x + 8 <= width = claims.len(): the load and store touch 8 values of
    // `out`; the gathers read only lanes whose index lies in 0..width (masked).
    unsafe {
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
            width: _mm256_set1_epi32(claims.len() as i32),
            lrmax: _mm256_set1_epi32(p.lr_max_diff),
            claims: claims.as_ptr() as *const i32,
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
    lrmax: __m256i,
    /// The best claim on each right pixel, `width` values.
    claims: *const i32,
}

impl ClaimsCheck {
    /// Lanes whose right pixel x - d has a claimant x_c with |x_c - x| > lrmax.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn fails(&self, d: __m256i) -> __m256i {
        let minus1 = _mm256_set1_epi32(-1);
        let j = _mm256_sub_epi32(self.xs, d);
        let j_in = _mm256_and_si256(self.valid, within(j, _mm256_setzero_si256(), self.width));
        // SAFETY: only lanes with 0 <= j < width are read, from `width` values.
        let c = unsafe { _mm256_mask_i32gather_epi32::<4>(minus1, self.claims, j, j_in) };
        let xc = _mm256_and_si256(c, _mm256_set1_epi32(0xFFFF));
        let far = _mm256_cmpgt_epi32(_mm256_abs_epi32(_mm256_sub_epi32(xc, self.xs)), self.lrmax);
        _mm256_andnot_si256(_mm256_cmpeq_epi32(c, minus1), far)
    }
}
