//! x86_64 entry points: each compiles the shared kernels (`aggregate`, `census`, `wta`)
//! for one instruction set, and adds the AVX-512 forms of the cost row and of the
//! per-pixel decision. The callers in `kernels` check the CPU first.

use std::arch::x86_64::*;

use super::aggregate::{row_pass, Horizontal, RowCtx};
use super::buffers::PathRow;
use super::census::census_rows;
use super::cost::{cost_row, pixel_cost, valid_lanes, CostInputs};
use super::lanes::{Avx2, Avx512};
use super::params::COST_INVALID;
use super::wta::{decide_row_with, winner_scalar, Winner, WtaParams};
use parallax_image::GrayImage;

#[target_feature(enable = "popcnt")]
pub(super) unsafe fn cost_row_popcnt(
    inputs: &CostInputs<'_>,
    min_d: i32,
    range: usize,
    dp: usize,
    cost: &mut [u8],
) {
    cost_row(inputs, min_d, range, dp, cost)
}

/// [`cost_row`] with VPOPCNTQ: eight disparities per instruction on pixels whose whole
/// range is inside the image.
#[target_feature(enable = "avx512f,avx512bw,avx512vpopcntdq,popcnt")]
pub(super) unsafe fn cost_row_avx512(
    inputs: &CostInputs<'_>,
    min_d: i32,
    range: usize,
    dp: usize,
    cost: &mut [u8],
) {
    let (l, r) = (inputs.census_l, inputs.census_r);
    let w = l.len();
    assert!(r.len() == w && cost.len() >= w * dp && range <= dp);
    assert!(inputs.grad_weight == 0 || (inputs.grad_l.len() >= w && inputs.grad_r.len() >= w));
    let full8 = range / 8 * 8;
    let rev = _mm512_set_epi64(0, 1, 2, 3, 4, 5, 6, 7);
    let gw = _mm512_set1_epi64(i64::from(inputs.grad_weight));
    for x in 0..w {
        let (lo, hi) = valid_lanes(x as i64, w as i64, min_d, range);
        if lo != 0 || hi != range {
            pixel_cost(inputs, x, min_d, range, &mut cost[x * dp..(x + 1) * dp]);
            continue;
        }
        let out = &mut cost[x * dp..(x + 1) * dp];
        let cl = _mm512_set1_epi64(l[x] as i64);
        let gl = _mm512_set1_epi64(i64::from(inputs.grad_l.get(x).copied().unwrap_or(0)));
        let top = x as i64 - i64::from(min_d);
        for j in (0..full8).step_by(8) {
            // right pixels top - j - 7 ..= top - j, lane order reversed to j ..= j + 7
            let first = (top - j as i64 - 7) as usize;
            // SAFETY: first + 7 = top - j <= top < w and first >= top - (range - 1) >= 0
            // (the whole range is valid at x); `out` has dp >= j + 8 lanes.
            unsafe {
                let v = _mm512_loadu_si512(r.as_ptr().add(first) as *const __m512i);
                let mut c =
                    _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_permutexvar_epi64(rev, v), cl));
                if inputs.grad_weight != 0 {
                    let g8 = _mm_loadl_epi64(inputs.grad_r.as_ptr().add(first) as *const __m128i);
                    let gr = _mm512_permutexvar_epi64(rev, _mm512_cvtepu8_epi64(g8));
                    let ad = _mm512_abs_epi64(_mm512_sub_epi64(gl, gr));
                    c = _mm512_add_epi64(c, _mm512_srli_epi64(_mm512_mul_epu32(ad, gw), 4));
                }
                _mm_storel_epi64(
                    out.as_mut_ptr().add(j) as *mut __m128i,
                    _mm512_cvtepi64_epi8(c),
                );
            }
        }
        for (j, o) in out.iter_mut().enumerate().take(range).skip(full8) {
            *o = inputs.at(x, (top - j as i64) as usize);
        }
        out[range..].fill(COST_INVALID);
    }
}

/// Declares one `#[target_feature]` entry point per instruction set (AVX2, AVX-512 BW) around
/// the same body, so the generic kernels it calls are compiled and inlined with that set's
/// features; inside the body `$lanes` names the set's [`super::lanes::Lanes`] type.
macro_rules! per_isa {
    ($(
        $(#[$attr:meta])*
        fn $avx2:ident / $avx512:ident <$lanes:ident> ($($arg:ident: $ty:ty),* $(,)?) $body:block
    )*) => {$(
        $(#[$attr])*
        #[target_feature(enable = "avx2")]
        pub(super) unsafe fn $avx2($($arg: $ty),*) {
            #[allow(dead_code)]
            type $lanes = Avx2;
            $body
        }

        $(#[$attr])*
        #[target_feature(enable = "avx512f,avx512bw,avx2")]
        pub(super) unsafe fn $avx512($($arg: $ty),*) {
            #[allow(dead_code)]
            type $lanes = Avx512;
            $body
        }
    )*};
}

per_isa! {
    /// The census rows, auto-vectorised for the set.
    fn census_avx2 / census_avx512<L>(
        img: &GrayImage,
        rows: std::ops::Range<usize>,
        rad: (usize, usize),
        out: &mut [u64],
        pad: &mut Vec<u8>,
        plane: &mut Vec<u8>,
    ) {
        census_rows(img, rows, rad, out, pad, plane)
    }

    /// One row of the path passes on the set's lanes.
    #[allow(clippy::too_many_arguments)]
    fn row_pass_avx2 / row_pass_avx512<L>(
        ctx: &RowCtx<'_>,
        prev: Option<[&PathRow; 3]>,
        cur: [&mut PathRow; 3],
        lr: &mut [u8],
        s_in: Option<&[u16]>,
        s_out: &mut [u16],
        horizontal: Horizontal,
    ) {
        // SAFETY: forwarded contract of `row_pass`.
        unsafe { row_pass::<L>(ctx, prev, cur, lr, s_in, s_out, horizontal) }
    }
}

#[target_feature(enable = "avx2")]
pub(super) unsafe fn decide_row_avx2(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    decide_row_with(p, s, out, right_best, |sx, x, rb| {
        winner_scalar(p, sx, x, (0, p.range), rb)
    })
}

/// [`decide_row_with`] with the AVX-512 pixel decision.
#[target_feature(enable = "avx512f,avx512bw,avx2")]
pub(super) unsafe fn decide_row_avx512(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    assert!(p.dp.is_multiple_of(32) && s.len() >= out.len() * p.dp);
    // SAFETY: the pixel slices have dp lanes and right_best has width + dp entries
    // (decide_row_with sizes it); this function runs with AVX-512 BW.
    decide_row_with(p, s, out, right_best, |sx, x, rb| unsafe {
        winner_avx512(p, sx, x, rb)
    })
}

/// The AVX-512 form of [`winner_scalar`] for a pixel whose lanes `0..range` are all valid:
/// lanes beyond the range hold costs above any valid one, so only the right-image keys
/// need masking.
#[inline(always)]
unsafe fn winner_avx512(p: &WtaParams, sx: &[u16], x: usize, right_best: &mut [u32]) -> Winner {
    // SAFETY (whole body): sx has dp lanes (a multiple of 32), right_best width + dp
    // entries and every index below is inside them (see each comment).
    unsafe {
        let ptr = sx.as_ptr();
        let nv = p.dp / 32;
        let load = |k: usize| _mm512_loadu_si512(ptr.add(32 * k) as *const __m512i);
        let all = _mm512_set1_epi16(-1);
        let mut m = all;
        for k in 0..nv {
            m = _mm512_min_epu16(m, load(k));
        }
        let min = hmin_u16(m);
        let vmin = _mm512_set1_epi16(min as i16);
        let mut best = 0;
        for k in 0..nv {
            let mask = _mm512_cmpeq_epu16_mask(load(k), vmin);
            if mask != 0 {
                best = 32 * k + mask.trailing_zeros() as usize;
                break;
            }
        }
        // lanes best - 1 ..= best + 1 (lane - (best - 1) in 0..=2, wrapping) are excluded
        let iota = _mm512_set_epi16(
            31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10,
            9, 8, 7, 6, 5, 4, 3, 2, 1, 0,
        );
        let from = _mm512_set1_epi16((best as i16).wrapping_sub(1));
        let two = _mm512_set1_epi16(2);
        let mut m2 = all;
        for k in 0..nv {
            let lane = _mm512_add_epi16(iota, _mm512_set1_epi16(32 * k as i16));
            let near = _mm512_cmple_epu16_mask(_mm512_sub_epi16(lane, from), two);
            m2 = _mm512_min_epu16(m2, _mm512_mask_mov_epi16(load(k), near, all));
        }
        let second = hmin_u16(m2);
        // right keys: lanes j..j+16 go to right pixels base - j - 15 ..= base - j
        let base = x as i64 - i64::from(p.min_d) + p.dp as i64;
        let iota32 = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
        let rev = _mm512_set_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let none = _mm512_set1_epi32(-1);
        for j in (0..p.range).step_by(16) {
            let cost = _mm512_cvtepu16_epi32(_mm256_loadu_si256(ptr.add(j) as *const __m256i));
            let keys = _mm512_or_si512(
                _mm512_slli_epi32(cost, 16),
                _mm512_add_epi32(iota32, _mm512_set1_epi32(j as i32)),
            );
            let n = (p.range - j).min(16);
            let valid: __mmask16 = if n == 16 { 0xFFFF } else { (1u16 << n) - 1 };
            let keys = _mm512_permutexvar_epi32(rev, _mm512_mask_mov_epi32(none, valid, keys));
            // base - j - 15 >= x - min_d + dp - dp + 1 >= 1: j + 15 < dp
            let at = right_best.as_mut_ptr().add((base - j as i64 - 15) as usize);
            let old = _mm512_loadu_si512(at as *const __m512i);
            _mm512_storeu_si512(at as *mut __m512i, _mm512_min_epu32(old, keys));
        }
        Winner { best, min, second }
    }
}

/// The minimum of 32 u16 lanes.
#[inline(always)]
unsafe fn hmin_u16(v: __m512i) -> u16 {
    // SAFETY: reached only from AVX-512 BW entry points.
    unsafe {
        let a = _mm256_min_epu16(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
        let m = _mm_min_epu16(_mm256_castsi256_si128(a), _mm256_extracti128_si256(a, 1));
        _mm_extract_epi16(_mm_minpos_epu16(m), 0) as u16
    }
}
