//! Per-row post-processing shared by every kernel: texture, uniqueness and
//! left-right filters, sub-pixel interpolation to 1/8 px (i16 fixed point).

use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};
use crate::geometry::{Geometry, RowCosts, NONE};
use crate::params::{LrCheck, MatcherParams, Subpixel};
use crate::simd::{Simd, StagePath};

#[cfg(target_arch = "x86_64")]
mod x86;
#[cfg(target_arch = "x86_64")]
use x86::SPARE_CLAIMS;
/// Spare claim slots (only the x86 path reads them).
#[cfg(not(target_arch = "x86_64"))]
const SPARE_CLAIMS: usize = 1;

/// Percent base of the uniqueness ratio.
const PERCENT: u32 = 100;

/// Filter settings resolved once per frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PostParams {
    pub texture_threshold: u32,
    pub uniqueness_ratio: u32,
    pub lr_max_diff: i32,
    /// The right image's own winner must agree everywhere (not only at the border).
    pub full_lr: bool,
    pub subpixel: Subpixel,
    pub refine_edges: bool,
}

impl PostParams {
    pub fn from_params(p: &MatcherParams) -> Self {
        Self {
            texture_threshold: p.texture_threshold,
            uniqueness_ratio: p.uniqueness_ratio,
            lr_max_diff: p.lr_max_diff,
            full_lr: p.lr_max_diff >= 0 && p.lr_check == LrCheck::Full,
            subpixel: p.subpixel,
            refine_edges: p.refine_edges,
        }
    }
}

/// Sub-pixel offset in 1/8 px of the minimum `c0` given its neighbours at d - 1
/// (`cm`) and d + 1 (`cp`); rounded half away from zero, clamped to +-1/2 px.
pub fn subpixel_offset_eighths(kind: Subpixel, cm: u16, c0: u16, cp: u16) -> i32 {
    if cm == NONE || cp == NONE {
        return 0;
    }
    let (cm, c0, cp) = (i32::from(cm), i32::from(c0), i32::from(cp));
    let den = subpixel_denominator(kind == Subpixel::Parabola, cm, c0, cp);
    if den <= 0 {
        return 0;
    }
    let num = SUBPIXEL_SCALE * (cm - cp);
    // Integer quotient truncated towards zero. Computed in f64, which is exact here:
    // both operands are below 2^22, so the correctly rounded quotient truncates to
    // the same integer (and f64 division is much cheaper than idiv).
    let rounded = (f64::from(2 * num + num.signum() * den) / f64::from(2 * den)) as i32;
    let half = SUBPIXEL_SCALE / 2;
    rounded.clamp(-half, half)
}

/// Twice the curvature of the fitted model (the sub-pixel quotient's denominator): the
/// parabola's, or the equiangular "V"'s steeper slope.
#[inline(always)]
fn subpixel_denominator(parabola: bool, cm: i32, c0: i32, cp: i32) -> i32 {
    if parabola {
        2 * (cm + cp - 2 * c0)
    } else {
        2 * (cm.max(cp) - c0)
    }
}

/// Scratch of the left-right check of one row.
#[derive(Default)]
pub(crate) struct LrScratch {
    /// Best left cost that claimed each right pixel, and its disparity index.
    cost: Vec<u16>,
    index: Vec<u16>,
    /// The vector path's buffers (`x86::finish_row_avx2`), 32-bit so that they can be
    /// gathered: the winner of each column that passes [`pixel`]'s tests (-1 if none),
    /// the right image's winners, the right pixel each column claims (`width`: none)
    /// with its claim (cost << 16 | x, u32::MAX: none), and the best claim on each right
    /// pixel (spare slots from `width` on, for the columns that claim none).
    cand: Vec<i32>,
    right: Vec<i32>,
    target: Vec<u32>,
    key: Vec<u32>,
    claims: Vec<u32>,
}

impl LrScratch {
    pub fn prepare(&mut self, width: usize) {
        self.cost.clear();
        self.cost.resize(width, NONE);
        self.index.clear();
        self.index.resize(width, NONE);
        for v in [&mut self.cand, &mut self.right] {
            v.clear();
            v.resize(width, -1);
        }
        for v in [&mut self.target, &mut self.key, &mut self.claims] {
            v.clear();
            v.resize(width, u32::MAX);
        }
        self.claims
            .extend(std::iter::repeat_n(u32::MAX, SPARE_CLAIMS));
    }

    pub fn bytes(&self) -> usize {
        2 * (self.cost.capacity() + self.index.capacity())
            + 4 * (self.cand.capacity()
                + self.right.capacity()
                + self.target.capacity()
                + self.key.capacity()
                + self.claims.capacity())
    }
}

/// Turns one row of kernel results into 1/8-px fixed-point disparities.
///
/// Left-right check (OpenCV `disp12MaxDiff` semantics): every left pixel that passed
/// the texture and uniqueness tests claims its right pixel x - d; the cheapest claim
/// wins. A pixel fails when neither floor(d) nor ceil(d) of its sub-pixel disparity
/// points at a right pixel whose winning claim lies within `lr_max_diff` of it.
/// With the full check (SVS, [`LrCheck::Full`]) a pixel must first agree with the
/// right image's own winner at x - d, unless that winner belongs to a left pixel that
/// is not a confident match itself ([`rival_confident`]); rejected pixels do not claim.
///
/// With AVX2 (and rows up to [`x86::MAX_WIDTH`]) this runs [`x86::finish_row_avx2`],
/// which gives the same codes as [`finish_row_scalar`] bit for bit (tested).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_row(
    simd: Simd,
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    lr: &mut LrScratch,
    out: &mut [i16],
) {
    #[cfg(target_arch = "x86_64")]
    if simd.stage_path() == StagePath::Avx2 && g.width <= x86::MAX_WIDTH {
        // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2.
        unsafe { x86::finish_row_avx2(g, p, row, texture, lr, out) };
        return;
    }
    finish_row_scalar(simd, g, p, row, texture, lr, out);
}

/// [`finish_row`] one column at a time: the reference of the vector path (`simd` only
/// picks the instruction set of the accept mask).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_row_scalar(
    simd: Simd,
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    lr: &mut LrScratch,
    out: &mut [i16],
) {
    let w = g.width;
    let check_lr = p.lr_max_diff >= 0;
    if check_lr {
        lr.cost.fill(NONE);
        lr.index.fill(NONE);
    }
    // Columns whose window runs past the left or right image edge compare
    // replicated pixels: they are left invalid.
    let x_end = w.saturating_sub(g.radius);
    let x_begin = g.radius.min(x_end);
    let x_mid = g.border_end().clamp(x_begin, x_end);
    out[..x_begin].fill(INVALID_CODE);
    out[x_end..w].fill(INVALID_CODE);
    for (x, o) in out.iter_mut().enumerate().take(x_mid).skip(x_begin) {
        *o = match pixel(p, row, texture, x) {
            // A minimum whose right window touches the left edge may continue
            // beyond the searchable range (or was found on replicated columns);
            // elsewhere in the border the runner-up must be clearly worse and the
            // right image's own winner must be this very disparity.
            Some(t)
                if g.right_window_touches_edge(x, usize::from(t))
                    || !right_confirms(g, p, row, x, t)
                    || !unique(row, x, BORDER_UNIQUENESS_FACTOR * p.uniqueness_ratio) =>
            {
                INVALID_CODE
            }
            Some(t) => accept(g, p, row, lr, x, t),
            None => INVALID_CODE,
        };
    }
    // The rest: the texture and uniqueness tests of 16 columns at a time give a
    // bit mask, and only the accepted columns (in increasing x, as the claims
    // need) run the left-right and sub-pixel steps.
    let mut x = x_mid;
    while x < x_end {
        let n = (x_end - x).min(ACCEPT_BLOCK);
        out[x..x + n].fill(INVALID_CODE);
        let mut bits = accept_bits(simd, p, row, texture, x, n);
        while bits != 0 {
            let xi = x + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let t = row.best[xi];
            if !p.full_lr
                || right_agrees(g, p, row, xi, t)
                || !rival_confident(g, p, row, texture, xi, t)
            {
                out[xi] = accept(g, p, row, lr, xi, t);
            }
        }
        x += n;
    }
    if !check_lr {
        return;
    }
    for (x, o) in out.iter_mut().enumerate().take(w) {
        if *o == INVALID_CODE {
            continue;
        }
        let d8 = i32::from(*o);
        let lo = d8.div_euclid(SUBPIXEL_SCALE);
        let hi = (d8 + SUBPIXEL_SCALE - 1).div_euclid(SUBPIXEL_SCALE);
        let fails = |d: i32| {
            let j = x as i64 - i64::from(d);
            match usize::try_from(j).ok().and_then(|j| lr.index.get(j)) {
                Some(&tr) if tr != NONE => {
                    (i32::from(tr) + g.min_disparity - d).abs() > p.lr_max_diff
                }
                _ => false,
            }
        };
        if fails(lo) && fails(hi) {
            *o = INVALID_CODE;
        }
    }
}

/// [`subpixel_offset_eighths`] without branches or division: the quotient is
/// clamped to +-1/2 px, so its magnitude is counted by comparisons,
/// |q| = #{m in 1..=4 : 2|num| + den >= 2 m den} (exact integers).
#[inline]
fn subpixel_branch_free(parabola: bool, cm: u16, c0: u16, cp: u16) -> i32 {
    let missing = cm == NONE || cp == NONE;
    let (cm, c0, cp) = (i32::from(cm), i32::from(c0), i32::from(cp));
    let den = subpixel_denominator(parabola, cm, c0, cp);
    let ok = !missing & (den > 0);
    let num = SUBPIXEL_SCALE * (cm - cp);
    let big = 2 * num.abs() + den;
    let mut mag = 0;
    for m in 1..=SUBPIXEL_SCALE / 2 {
        mag += i32::from(big >= 2 * m * den);
    }
    if ok {
        num.signum() * mag
    } else {
        0
    }
}

/// Columns per accept mask.
const ACCEPT_BLOCK: usize = 16;

/// An accepted pixel with winner t: its claim on the right pixel x - d (OpenCV's
/// check; the cheapest claim wins, the first on ties) and its 1/8-px disparity.
#[inline(always)]
fn accept(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    lr: &mut LrScratch,
    x: usize,
    t: u16,
) -> i16 {
    if p.lr_max_diff >= 0 {
        let j = right_pixel(g, x, t);
        if let Ok(j) = usize::try_from(j) {
            if j < g.width && row.cost[x] < lr.cost[j] {
                lr.cost[j] = row.cost[x];
                lr.index[j] = t;
            }
        }
    }
    code_of(g, p, row, x, t)
}

/// The 1/8-px code of an accepted column with winner t (sub-pixel offset included).
#[inline(always)]
pub(super) fn code_of(g: &Geometry, p: &PostParams, row: &RowCosts, x: usize, t: u16) -> i16 {
    let off = subpixel_branch_free(
        p.subpixel == Subpixel::Parabola,
        row.cost_dm1[x],
        row.cost[x],
        row.cost_dp1[x],
    );
    ((g.min_disparity + i32::from(t)) * SUBPIXEL_SCALE + off) as i16
}

/// Bit i: column x0 + i (i < n <= 16) passes [`pixel`]'s tests.
fn accept_bits(
    simd: Simd,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    x0: usize,
    n: usize,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if simd.stage_path() == StagePath::Avx2 && n == ACCEPT_BLOCK {
        let (b, c, s2, t) = (
            &row.best[x0..],
            &row.cost[x0..],
            &row.second[x0..],
            &texture[x0..],
        );
        assert!(b.len() >= n && c.len() >= n && s2.len() >= n && t.len() >= n);
        // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2; every slice
        // holds the 16 values read.
        return unsafe { accept_bits_avx2(p, b, c, s2, t) };
    }
    let _ = simd;
    (0..n).fold(0, |bits, i| {
        bits | (u32::from(pixel(p, row, texture, x0 + i).is_some()) << i)
    })
}

/// [`pixel`]'s tests on 16 columns, in u32 lanes with the same wrapping arithmetic.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accept_bits_avx2(
    p: &PostParams,
    best: &[u16],
    cost: &[u16],
    second: &[u16],
    texture: &[u16],
) -> u32 {
    use std::arch::x86_64::*;
    let ld = |v: &[u16], half: usize| {
        // SAFETY: the caller asserted that every slice holds the 16 values read, and
        // half < 2, so the 8 values at 8 * half lie inside it.
        let lo = unsafe { _mm_loadu_si128(v.as_ptr().add(8 * half) as *const __m128i) };
        _mm256_cvtepu16_epi32(lo)
    };
    let sign = _mm256_set1_epi32(i32::MIN);
    // unsigned a > b
    let gt = |a: __m256i, b: __m256i| {
        _mm256_cmpgt_epi32(_mm256_xor_si256(a, sign), _mm256_xor_si256(b, sign))
    };
    let ratio = _mm256_set1_epi32(p.uniqueness_ratio as i32);
    let thr = _mm256_set1_epi32(p.texture_threshold as i32);
    // floor(v / 100) = (v * DIV100_MAGIC) >> DIV100_SHIFT for every u32 v
    let magic = _mm256_set1_epi32(DIV100_MAGIC as i32);
    let none = _mm256_set1_epi32(i32::from(NONE));
    let mut bits = 0u32;
    for half in 0..2 {
        let (t, c0, s2, tex) = (
            ld(best, half),
            ld(cost, half),
            ld(second, half),
            ld(texture, half),
        );
        let prod = _mm256_mullo_epi32(c0, ratio);
        let even = _mm256_srli_epi64(_mm256_mul_epu32(prod, magic), DIV100_SHIFT);
        let odd = _mm256_srli_epi64(
            _mm256_mul_epu32(_mm256_srli_epi64(prod, 32), magic),
            DIV100_SHIFT,
        );
        let q = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0b1010_1010);
        let lim = _mm256_add_epi32(c0, q);
        let tex_ok = _mm256_xor_si256(gt(thr, tex), _mm256_set1_epi32(-1));
        let ok = _mm256_andnot_si256(
            _mm256_cmpeq_epi32(t, none),
            _mm256_and_si256(tex_ok, _mm256_and_si256(gt(s2, c0), gt(s2, lim))),
        );
        bits |= (_mm256_movemask_ps(_mm256_castsi256_ps(ok)) as u32) << (8 * half);
    }
    bits
}

/// u32 division by [`PERCENT`] as a multiply and shift.
#[cfg(target_arch = "x86_64")]
const DIV100_MAGIC: u32 = 0x51EB_851F;
#[cfg(target_arch = "x86_64")]
const DIV100_SHIFT: i32 = 37;

/// The right pixel x - d that column x matches at disparity index t (may lie outside the image).
#[inline(always)]
fn right_pixel(g: &Geometry, x: usize, t: u16) -> i64 {
    x as i64 - i64::from(g.min_disparity) - i64::from(t)
}

/// The right image's winner at x - d is within `lr_max_diff` of t (always true when off).
fn right_agrees(g: &Geometry, p: &PostParams, row: &RowCosts, x: usize, t: u16) -> bool {
    if p.lr_max_diff < 0 {
        return true;
    }
    let j = right_pixel(g, x, t);
    match usize::try_from(j).ok().and_then(|j| row.right.get(j)) {
        Some(&tr) if tr != NONE => (i32::from(tr) - i32::from(t)).abs() <= p.lr_max_diff,
        _ => true,
    }
}

/// Whether the full check's disagreement is evidence: the right winner at x - d points
/// at another left pixel, and that pixel is a confident match (it passes the texture and
/// uniqueness tests) whose own winner is the right winner's disparity. A right winner
/// taken from an ambiguous or textureless left pixel says nothing about this one.
fn rival_confident(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    x: usize,
    t: u16,
) -> bool {
    let j = right_pixel(g, x, t);
    let Some(&tr) = usize::try_from(j).ok().and_then(|j| row.right.get(j)) else {
        return true;
    };
    if tr == NONE {
        return true;
    }
    let rival = j + i64::from(g.min_disparity) + i64::from(tr);
    match usize::try_from(rival).ok().filter(|&r| r < g.width) {
        Some(r) => pixel(p, row, texture, r)
            .is_some_and(|t2| (i32::from(t2) - i32::from(tr)).abs() <= p.lr_max_diff),
        None => true,
    }
}

/// At the truncated left border: with the left-right check on, the right image's
/// winner at x - d must exist and be t itself (there the left search cannot see
/// every candidate, so only an exact confirmation counts).
fn right_confirms(g: &Geometry, p: &PostParams, row: &RowCosts, x: usize, t: u16) -> bool {
    if p.lr_max_diff < 0 {
        return true;
    }
    let j = right_pixel(g, x, t);
    matches!(usize::try_from(j).ok().and_then(|j| row.right.get(j)), Some(&tr) if tr == t)
}

/// Where the search is truncated, the uniqueness margin is this many times larger.
const BORDER_UNIQUENESS_FACTOR: u32 = 3;

/// The runner-up costs more than (1 + ratio/100) times the winner.
fn unique(row: &RowCosts, x: usize, ratio: u32) -> bool {
    let c0 = u32::from(row.cost[x]);
    let second = u32::from(row.second[x]);
    second > c0 && second > c0 + c0 * ratio / PERCENT
}

/// Texture and uniqueness tests; the winner's disparity index when it passes.
fn pixel(p: &PostParams, row: &RowCosts, texture: &[u16], x: usize) -> Option<u16> {
    let t = row.best[x];
    if t == NONE {
        return None;
    }
    if p.texture_threshold > 0 && u32::from(texture[x]) < p.texture_threshold {
        return None;
    }
    // A distant disparity as good as the winner is always ambiguous.
    if !unique(row, x, p.uniqueness_ratio) {
        return None;
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_neighbours_give_zero_offset() {
        for k in [Subpixel::Parabola, Subpixel::Equiangular] {
            assert_eq!(subpixel_offset_eighths(k, 50, 10, 50), 0);
        }
    }

    #[test]
    fn v_shaped_cost_is_recovered_exactly_by_equiangular() {
        // cost = 40 |d - 0.25|: cm = 50, c0 = 10, cp = 30 -> +0.25 px = +2/8
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, 50, 10, 30),
            2
        );
        // the parabola is pulled towards the integer: (50-30)/(2*(50+30-20)) = 1/6 px
        assert_eq!(subpixel_offset_eighths(Subpixel::Parabola, 50, 10, 30), 1);
        // mirrored
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, 30, 10, 50),
            -2
        );
    }

    #[test]
    fn float_quotient_equals_integer_quotient() {
        for cm in (0..3000u16).step_by(37) {
            for cp in (0..3000u16).step_by(41) {
                let c0 = cm.min(cp) / 2;
                for k in [Subpixel::Parabola, Subpixel::Equiangular] {
                    let (a, b, c) = (i32::from(cm), i32::from(c0), i32::from(cp));
                    let den = match k {
                        Subpixel::Parabola => 2 * (a + c - 2 * b),
                        Subpixel::Equiangular => 2 * (a.max(c) - b),
                    };
                    let num = 8 * (a - c);
                    let want = if den <= 0 {
                        0
                    } else {
                        ((2 * num + num.signum() * den) / (2 * den)).clamp(-4, 4)
                    };
                    assert_eq!(subpixel_offset_eighths(k, cm, c0, cp), want);
                }
            }
        }
    }

    #[test]
    fn branch_free_subpixel_equals_subpixel_offset() {
        let check = |cm: u16, c0: u16, cp: u16| {
            for (k, parabola) in [(Subpixel::Parabola, true), (Subpixel::Equiangular, false)] {
                assert_eq!(
                    subpixel_branch_free(parabola, cm, c0, cp),
                    subpixel_offset_eighths(k, cm, c0, cp),
                    "{k:?} {cm} {c0} {cp}"
                );
            }
        };
        // dense near the minimum, where the offset takes every value in -4..=4
        for cm in 0..120u16 {
            for cp in 0..120u16 {
                for c0 in (0..=cm.min(cp)).step_by(3) {
                    check(cm, c0, cp);
                }
            }
        }
        let vals = [0u16, 1, 2, 3, 7, 10, 50, 99, 1000, 4095, 30000, 65534, NONE];
        for &cm in &vals {
            for &c0 in &vals {
                for &cp in &vals {
                    check(cm, c0, cp);
                }
            }
        }
    }

    /// A xorshift64 stream from `seed`: each call a draw in `0..n` (`0` for `n` = 0).
    fn below(seed: u64) -> impl FnMut(u64) -> u64 {
        let mut s = seed;
        move |n| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s % n.max(1)
        }
    }

    /// The AVX2 accept mask equals [`pixel`] column by column, also where the
    /// uniqueness arithmetic wraps (huge ratios) and for huge texture thresholds.
    #[test]
    fn accept_mask_equals_pixel_tests() {
        if !Simd::Avx2.is_supported() {
            return;
        }
        let mut next = below(0x9E37_79B9_7F4A_7C15);
        let n = ACCEPT_BLOCK;
        for case in 0..400 {
            let spread = [8u64, 300, 65536][case % 3];
            let mut col = |none_every: u64| -> Vec<u16> {
                (0..n)
                    .map(|_| {
                        if next(none_every) == 0 {
                            NONE
                        } else {
                            next(spread) as u16
                        }
                    })
                    .collect()
            };
            let row = RowCosts {
                best: col(7),
                cost: col(50),
                cost_dm1: col(50),
                cost_dp1: col(50),
                second: col(9),
                right: col(9),
            };
            let texture = col(1000);
            let p = PostParams {
                texture_threshold: [0u32, 10, 200, 70000, u32::MAX][case % 5],
                uniqueness_ratio: [0u32, 15, 100, 1_000_000, u32::MAX / 3][case / 5 % 5],
                lr_max_diff: 1,
                full_lr: true,
                subpixel: Subpixel::Equiangular,
                refine_edges: true,
            };
            assert_eq!(
                accept_bits(Simd::Avx2, &p, &row, &texture, 0, n),
                accept_bits(Simd::Scalar, &p, &row, &texture, 0, n),
                "case {case}: {p:?}"
            );
        }
    }

    /// The AVX2 row filter gives the scalar codes on random rows: every geometry
    /// (border, negative minimum disparity), both left-right checks and none, both
    /// sub-pixel models, ties between claims, and scratch reused across rows.
    #[test]
    fn vector_finish_row_equals_scalar_finish_row() {
        if !Simd::Avx2.is_supported() {
            return;
        }
        let mut next = below(0x2545_F491_4F6C_DD1D);
        let mut fast_lr = LrScratch::default();
        for case in 0..3000 {
            let width = 1 + next(140) as usize;
            let radius = next(7) as usize;
            let range = 1 + next(width as u64) as usize;
            let min_d = next(21) as i32 - 10;
            let g = Geometry::new(width, radius, min_d, range);
            let spread = [4u64, 40, 3000, 65535][case % 4];
            let sometimes_none = |v: u64, every: u64| {
                if v.is_multiple_of(every) {
                    NONE
                } else {
                    v as u16
                }
            };
            let col = |f: &mut dyn FnMut() -> u16| (0..width).map(|_| f()).collect::<Vec<u16>>();
            let best = col(&mut || sometimes_none(1 + next(range as u64 * 11), 11) % range as u16);
            let best = best
                .iter()
                .map(|&b| if next(9) == 0 { NONE } else { b })
                .collect();
            let row = RowCosts {
                best,
                cost: col(&mut || next(spread) as u16),
                cost_dm1: col(&mut || {
                    if next(13) == 0 {
                        NONE
                    } else {
                        next(spread) as u16
                    }
                }),
                cost_dp1: col(&mut || {
                    if next(13) == 0 {
                        NONE
                    } else {
                        next(spread) as u16
                    }
                }),
                second: col(&mut || next(2 * spread) as u16),
                right: col(&mut || {
                    if next(6) == 0 {
                        NONE
                    } else {
                        next(range as u64) as u16
                    }
                }),
            };
            let texture = col(&mut || next(60) as u16);
            let lr_max_diff = [-1, 0, 1, 3, 40][case / 4 % 5];
            let p = PostParams {
                texture_threshold: [0u32, 10, 30, 70000][case / 20 % 4],
                uniqueness_ratio: [0u32, 15, 60, 1_000_000][case / 80 % 4],
                lr_max_diff,
                full_lr: lr_max_diff >= 0 && case % 3 != 0,
                subpixel: [Subpixel::Equiangular, Subpixel::Parabola][case / 2 % 2],
                refine_edges: false,
            };
            let mut truth = vec![0i16; width];
            let mut lr = LrScratch::default();
            lr.prepare(width);
            finish_row_scalar(Simd::Scalar, &g, &p, &row, &texture, &mut lr, &mut truth);
            let mut fast = vec![0i16; width];
            finish_row(Simd::Avx2, &g, &p, &row, &texture, &mut fast_lr, &mut fast);
            assert_eq!(fast, truth, "case {case}: {g:?} {p:?}");
        }
    }

    #[test]
    fn missing_neighbour_gives_no_offset() {
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, NONE, 10, 30),
            0
        );
    }
}
