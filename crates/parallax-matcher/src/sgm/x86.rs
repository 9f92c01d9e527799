//! x86_64 entry points: each compiles the shared kernels (`aggregate`, `census`, `wta`)
//! for one instruction set, and adds the AVX-512 forms of the census, the cost row and
//! the decision. The callers in `kernels` check the CPU first.

use std::arch::x86_64::*;

use super::aggregate::{row_pass, Horizontal, RowCtx};
use super::buffers::PathRow;
use super::census::census_rows;
use super::cost::valid_lanes;
use super::cost::{cost_row, CostInputs, CostScratch};
use super::lanes::{Avx2, Avx512};
use super::params::COST_INVALID;
use super::wta::{code_of, decide_row_with, start_row, winner_scalar, Winner, WtaParams};
use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};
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

/// [`cost_row`] with VPOPCNTQ, 64 disparities of a pixel per group of eight popcounts.
///
/// The right row is copied once per row into `scratch` reversed and clamped to the image
/// (as the scalar cost clamps), so the right pixels of a pixel's disparities d, d + 1, …
/// are consecutive. Popcount k holds disparities 8k + i in its qword lanes i; the eight
/// are shifted into byte k of each qword and one byte permute puts the group in lane
/// order. The right gradients are reversed the same way, so a pixel's 64 are one load.
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi,avx512vpopcntdq,popcnt")]
pub(super) unsafe fn cost_row_avx512(
    inputs: &CostInputs<'_>,
    min_d: i32,
    range: usize,
    dp: usize,
    cost: &mut [u8],
    scratch: &mut CostScratch,
) {
    let (l, r) = (inputs.census_l, inputs.census_r);
    let w = l.len();
    assert!(r.len() == w && cost.len() >= w * dp && range <= dp && dp.is_multiple_of(32));
    let grad = inputs.grad_weight != 0;
    assert!(!grad || (inputs.grad_l.len() >= w && inputs.grad_r.len() >= w));
    // the gradient table below covers differences up to 127 (x-Sobel responses are at
    // most 2 x PREFILTER_CAP_MAX = 126); anything else takes the scalar cost
    let any_high = |g: &[u8]| g[..w].iter().fold(0u8, |a, &v| a | v) > 127;
    if w == 0 || (grad && (any_high(inputs.grad_l) || any_high(inputs.grad_r))) {
        cost_row(inputs, min_d, range, dp, cost);
        return;
    }
    let dpv = dp.div_ceil(64) * 64;
    // entry i: right pixel top − i, clamped; pixel x, lane d reads entry w − 1 − x + d
    let top = w as i64 - 1 - i64::from(min_d);
    let n = w + dpv;
    // entries i with top − i inside 0..w: i in top − (w − 1) ..= top
    let lo = (top - (w as i64 - 1)).clamp(0, n as i64) as usize;
    let hi = (top + 1).clamp(0, n as i64) as usize;
    fn reversed<T: Copy>(out: &mut Vec<T>, src: &[T], n: usize, lo: usize, hi: usize, top: i64) {
        // entries before lo read right pixels past the last one; after hi, before the first
        let (first, last) = (src[0], src[src.len() - 1]);
        out.clear();
        out.resize(lo, last);
        let hi = hi.max(lo);
        if hi > lo {
            // top − i for i in lo..hi: from top − lo down to top − hi + 1
            let start = (top - hi as i64 + 1) as usize;
            out.extend(src[start..start + (hi - lo)].iter().rev());
        }
        out.resize(n, first);
    }
    reversed(&mut scratch.census, r, n, lo, hi, top);
    if grad {
        reversed(&mut scratch.grad, inputs.grad_r, n, lo, hi, top);
    }
    let (rrev, grev) = (&scratch.census[..n], &scratch.grad[..]);
    let table: [u8; 128] =
        std::array::from_fn(|a| (a * usize::from(inputs.grad_weight) / 16).min(255) as u8);
    // byte j of the group comes from byte 8 (j mod 8) + j / 8 of the shifted popcounts
    let order: [u8; 64] = std::array::from_fn(|j| (8 * (j % 8) + j / 8) as u8);
    let groups = dpv / 64;
    let lanes = |n: usize| -> u64 {
        if n >= 64 {
            u64::MAX
        } else {
            (1u64 << n) - 1
        }
    };
    // SAFETY (whole body): every index is inside the buffers (see each comment); this
    // function runs with AVX-512 BW, VBMI and VPOPCNTDQ (checked by the caller).
    unsafe {
        let t_lo = _mm512_loadu_si512(table.as_ptr() as *const __m512i);
        let t_hi = _mm512_loadu_si512(table.as_ptr().add(64) as *const __m512i);
        let perm = _mm512_loadu_si512(order.as_ptr() as *const __m512i);
        let invalid = _mm512_set1_epi8(COST_INVALID as i8);
        for (x, &lx) in l.iter().enumerate() {
            let cl = _mm512_set1_epi64(lx as i64);
            let gl = _mm512_set1_epi8(if grad { inputs.grad_l[x] as i8 } else { 0 });
            let out = cost.as_mut_ptr().add(x * dp);
            for g in 0..groups {
                // entries w − 1 − x + 64g ..+ 64 (< n: x >= 0, 64g + 64 <= dpv)
                let base = rrev.as_ptr().add(w - 1 - x + 64 * g);
                // popcount k only where one of its disparities 64g + 8k + i is in the
                // range (80 disparities: two of the second group's eight)
                let needed = range.saturating_sub(64 * g).div_ceil(8);
                let pop = |k: usize| {
                    if k < needed {
                        let c = _mm512_loadu_si512(base.add(8 * k) as *const __m512i);
                        _mm512_popcnt_epi64(_mm512_xor_si512(c, cl))
                    } else {
                        _mm512_setzero_si512()
                    }
                };
                let t0 = _mm512_ternarylogic_epi64(
                    pop(0),
                    _mm512_slli_epi64(pop(1), 8),
                    _mm512_slli_epi64(pop(2), 16),
                    0xFE,
                );
                let t1 = _mm512_ternarylogic_epi64(
                    _mm512_slli_epi64(pop(3), 24),
                    _mm512_slli_epi64(pop(4), 32),
                    _mm512_slli_epi64(pop(5), 40),
                    0xFE,
                );
                let t2 = _mm512_ternarylogic_epi64(
                    _mm512_slli_epi64(pop(6), 48),
                    _mm512_slli_epi64(pop(7), 56),
                    t0,
                    0xFE,
                );
                let mut c = _mm512_permutexvar_epi8(perm, _mm512_or_si512(t1, t2));
                if grad {
                    let gr =
                        _mm512_loadu_si512(grev.as_ptr().add(w - 1 - x + 64 * g) as *const __m512i);
                    let ad = _mm512_abs_epi8(_mm512_sub_epi8(gl, gr));
                    c = _mm512_add_epi8(c, _mm512_permutex2var_epi8(t_lo, ad, t_hi));
                }
                let valid = lanes(range.saturating_sub(64 * g));
                let c = _mm512_mask_mov_epi8(invalid, valid, c);
                // the last group of a dp that is not a multiple of 64 stores 32 lanes
                _mm512_mask_storeu_epi8(out.add(64 * g) as *mut i8, lanes(dp - 64 * g), c);
            }
        }
    }
}

/// The census rows, auto-vectorised for AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn census_avx2(
    img: &GrayImage,
    rows: std::ops::Range<usize>,
    rad: (usize, usize),
    out: &mut [u64],
    pad: &mut Vec<u8>,
    plane: &mut Vec<u8>,
) {
    census_rows(img, rows, rad, out, pad, plane)
}

/// [`census_rows`] on AVX-512 BW: 64 pixels at a time, each neighbour one byte compare
/// into a mask that sets its bit in one of eight byte planes, then the planes transposed
/// into the pixels' u64 codes (byte b = plane b).
#[target_feature(enable = "avx512f,avx512bw,avx2")]
pub(super) unsafe fn census_avx512(
    img: &GrayImage,
    rows: std::ops::Range<usize>,
    (rx, ry): (usize, usize),
    out: &mut [u64],
    pad: &mut Vec<u8>,
    _plane: &mut Vec<u8>,
) {
    let (w, h) = (img.width(), img.height());
    let (pw, wh, ww) = (w + 2 * rx, 2 * ry + 1, 2 * rx + 1);
    assert!(out.len() >= rows.len() * w && wh * ww - 1 <= 64 && rows.end <= h);
    // every context row once, padded left and right by replication: pad row t is image
    // row rows.start + t − ry (clamped), so output row k's window is pad rows k..k + wh
    let n_pad = rows.len() + 2 * ry;
    pad.resize(pw * n_pad, 0);
    for t in 0..n_pad {
        let yy = (rows.start + t).saturating_sub(ry).min(h - 1);
        let src = img.row(yy);
        let dst = &mut pad[t * pw..(t + 1) * pw];
        dst[..rx].fill(src[0]);
        dst[rx..rx + w].copy_from_slice(src);
        dst[rx + w..].fill(src[w - 1]);
    }
    let mut codes = [0u64; 64];
    for k in 0..rows.len() {
        let window = &pad[k * pw..(k + wh) * pw];
        let bits = &mut out[k * w..(k + 1) * w];
        for x0 in (0..w).step_by(64) {
            let n = (w - x0).min(64);
            let m: u64 = if n == 64 { u64::MAX } else { (1 << n) - 1 };
            // SAFETY: every load starts inside `window` (row i, column dx + x0 < pw) and its
            // lanes past n are masked off; the stores go to the 64-entry `codes`; this
            // function runs with AVX-512 BW.
            unsafe {
                let at = |i: usize, dx: usize| {
                    _mm512_maskz_loadu_epi8(m, window.as_ptr().add(i * pw + dx + x0) as *const i8)
                };
                let centre = at(ry, rx);
                let mut planes = [_mm512_setzero_si512(); 8];
                let mut bit = 0;
                for i in 0..wh {
                    for dx in 0..ww {
                        if i == ry && dx == rx {
                            continue;
                        }
                        let darker = _mm512_cmplt_epu8_mask(at(i, dx), centre);
                        let pl = &mut planes[bit / 8];
                        *pl = _mm512_mask_add_epi8(
                            *pl,
                            darker,
                            *pl,
                            _mm512_set1_epi8(1 << (bit % 8)),
                        );
                        bit += 1;
                    }
                }
                let [p0, p1, p2, p3, p4, p5, p6, p7] = planes;
                // per 128-bit lane L: pixels 16L + ..., bytes (b0, b1) ... (b0..b7)
                let (a0, a1) = (_mm512_unpacklo_epi8(p0, p1), _mm512_unpackhi_epi8(p0, p1));
                let (b0, b1) = (_mm512_unpacklo_epi8(p2, p3), _mm512_unpackhi_epi8(p2, p3));
                let (c0, c1) = (_mm512_unpacklo_epi8(p4, p5), _mm512_unpackhi_epi8(p4, p5));
                let (d0, d1) = (_mm512_unpacklo_epi8(p6, p7), _mm512_unpackhi_epi8(p6, p7));
                let e = [
                    _mm512_unpacklo_epi16(a0, b0),
                    _mm512_unpackhi_epi16(a0, b0),
                    _mm512_unpacklo_epi16(a1, b1),
                    _mm512_unpackhi_epi16(a1, b1),
                ];
                let f = [
                    _mm512_unpacklo_epi16(c0, d0),
                    _mm512_unpackhi_epi16(c0, d0),
                    _mm512_unpacklo_epi16(c1, d1),
                    _mm512_unpackhi_epi16(c1, d1),
                ];
                // g[s]: in lane L the codes of pixels 16L + 2s, 16L + 2s + 1
                let mut g = [_mm512_setzero_si512(); 8];
                for q in 0..4 {
                    g[2 * q] = _mm512_unpacklo_epi32(e[q], f[q]);
                    g[2 * q + 1] = _mm512_unpackhi_epi32(e[q], f[q]);
                }
                // a 4x4 transpose of 128-bit lanes per half: pixels 16L + 8h + 0..8
                for hh in 0..2 {
                    let [g0, g1, g2, g3] = [g[4 * hh], g[4 * hh + 1], g[4 * hh + 2], g[4 * hh + 3]];
                    let u0 = _mm512_shuffle_i64x2(g0, g1, 0x44);
                    let u1 = _mm512_shuffle_i64x2(g0, g1, 0xEE);
                    let u2 = _mm512_shuffle_i64x2(g2, g3, 0x44);
                    let u3 = _mm512_shuffle_i64x2(g2, g3, 0xEE);
                    let t = [
                        _mm512_shuffle_i64x2(u0, u2, 0x88),
                        _mm512_shuffle_i64x2(u0, u2, 0xDD),
                        _mm512_shuffle_i64x2(u1, u3, 0x88),
                        _mm512_shuffle_i64x2(u1, u3, 0xDD),
                    ];
                    for (lane, v) in t.into_iter().enumerate() {
                        let dst = codes.as_mut_ptr().add(16 * lane + 8 * hh);
                        _mm512_storeu_si512(dst as *mut __m512i, v);
                    }
                }
            }
            bits[x0..x0 + n].copy_from_slice(&codes[..n]);
        }
    }
}

/// Declares one `#[target_feature]` entry point per instruction set around the same body, so
/// the generic kernels it calls are compiled and inlined with that set's features; inside
/// the body `$lanes` names the set's [`super::lanes::Lanes`] type. Three sets: AVX2, the
/// AVX2 lanes with AVX-512 VL (32 vector registers instead of 16: no spills of the per-path
/// constants, for ranges padded to 32 but not 64 lanes on AVX-512 machines) and AVX-512 BW.
macro_rules! per_isa {
    ($(
        $(#[$attr:meta])*
        fn $avx2:ident / $avx2_vl:ident / $avx512:ident <$lanes:ident>
            ($($arg:ident: $ty:ty),* $(,)?) $body:block
    )*) => {$(
        $(#[$attr])*
        #[target_feature(enable = "avx2")]
        pub(super) unsafe fn $avx2($($arg: $ty),*) {
            #[allow(dead_code)]
            type $lanes = Avx2;
            $body
        }

        $(#[$attr])*
        #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
        pub(super) unsafe fn $avx2_vl($($arg: $ty),*) {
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
    /// One row of the path passes on the set's lanes.
    #[allow(clippy::too_many_arguments)]
    fn row_pass_avx2 / row_pass_avx2_vl / row_pass_avx512<L>(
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

/// [`decide_row_with`] with the AVX-512 pixel decision. The right image's winners are
/// kept in a rolling window (lane j: right pixel x − min_d − j, shifted one lane per
/// pixel) rather than read and written back at a one-pixel offset per pixel (which
/// stalls on store forwarding); the right pixel leaving the window is complete and goes
/// to `right_best`. A pixel whose range is cut by an image edge has the same winner
/// (lanes beyond the edge compare the edge pixel) and adds only its valid lanes.
#[target_feature(enable = "avx512f,avx512bw,avx2")]
pub(super) unsafe fn decide_row_avx512(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    // the common lane counts with the window in registers and the loops unrolled
    // SAFETY: this function runs with AVX-512 BW.
    unsafe {
        match p.dp {
            32 => decide_row_avx512_in_registers::<2>(p, s, out, right_best),
            64 => decide_row_avx512_in_registers::<4>(p, s, out, right_best),
            96 => decide_row_avx512_in_registers::<6>(p, s, out, right_best),
            128 => decide_row_avx512_in_registers::<8>(p, s, out, right_best),
            _ => decide_row_avx512_any(p, s, out, right_best),
        }
    }
}

/// [`decide_row_avx512`] for `dp = 16 G` lanes: the rolling window is G registers.
#[inline(always)]
unsafe fn decide_row_avx512_in_registers<const G: usize>(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    let (w, dp) = (out.len(), p.dp);
    assert!(dp == 16 * G && G.is_multiple_of(2) && s.len() >= w * dp && p.range <= dp);
    start_row(p, w, right_best, 0);
    let md = i64::from(p.min_d);
    let entries = (w + dp) as i64;
    let threshold = p.ambiguous_threshold();
    // SAFETY (whole body): the pixel slices have dp lanes, every entry written is checked
    // to lie inside `right_best`; reached from AVX-512 BW entry points only.
    unsafe {
        let iota = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
        let none = _mm512_set1_epi32(-1);
        let mask = |g: usize, lo: usize, hi: usize| -> __mmask16 {
            let bits = |n: usize| -> u32 { (1u32 << n.saturating_sub(16 * g).min(16)) - 1 };
            (bits(hi) & !bits(lo)) as __mmask16
        };
        let full: [__mmask16; G] = std::array::from_fn(|g| mask(g, 0, p.range));
        let lane_of: [__m512i; G] =
            std::array::from_fn(|g| _mm512_add_epi32(iota, _mm512_set1_epi32(16 * g as i32)));
        let mut win = [none; G];
        for x in 0..w {
            let (lo, hi) = valid_lanes(x as i64, w as i64, p.min_d, p.range);
            let sx = &s[x * dp..(x + 1) * dp];
            // the right pixel leaving the window, (x − 1) − min_d − (dp − 1), is complete:
            // entry x − min_d
            let leaving = x as i64 - md;
            if (0..entries).contains(&leaving) {
                let top = _mm512_extracti32x4_epi32(win[G - 1], 3);
                right_best[leaving as usize] = _mm_extract_epi32(top, 3) as u32;
            }
            let interior = lo == 0 && hi == p.range;
            for g in (0..G).rev() {
                let below = if g > 0 { win[g - 1] } else { none };
                // lane i: old lane i − 1 (lane 0: the group below's last lane)
                let shifted = _mm512_alignr_epi32(win[g], below, 15);
                let cost = _mm512_cvtepu16_epi32(_mm256_loadu_si256(
                    sx.as_ptr().add(16 * g) as *const __m256i
                ));
                let keys = _mm512_or_si512(_mm512_slli_epi32(cost, 16), lane_of[g]);
                let valid = if interior { full[g] } else { mask(g, lo, hi) };
                win[g] = _mm512_mask_min_epu32(shifted, valid, shifted, keys);
            }
            out[x] = if lo == hi {
                INVALID_CODE
            } else {
                code_of(p, sx, &winner_avx512(sx, &threshold), (lo, hi))
            };
        }
        // the window as the last pixel left it: right pixel w − 1 − min_d − j at entry
        // w − 1 − min_d − j + dp
        let mut last = [0u32; 128];
        for (g, v) in win.iter().enumerate() {
            _mm512_storeu_si512(last.as_mut_ptr().add(16 * g) as *mut __m512i, *v);
        }
        let at0 = w as i64 - 1 - md + dp as i64;
        for (j, &v) in last[..dp].iter().enumerate() {
            let at = at0 - j as i64;
            if (0..entries).contains(&at) {
                right_best[at as usize] = v;
            }
        }
    }
    // SAFETY: this function runs with AVX-512 BW.
    unsafe { lr_check_avx512(p, out, right_best) }
}

/// [`decide_row_avx512`] for any multiple of 32 lanes: the window in memory.
#[inline(always)]
unsafe fn decide_row_avx512_any(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    let (w, dp) = (out.len(), p.dp);
    assert!(dp.is_multiple_of(32) && s.len() >= w * dp && p.range <= dp);
    // the window lives after the row's own entries
    start_row(p, w, right_best, dp);
    let md = i64::from(p.min_d);
    let (rb, window) = right_best.split_at_mut(w + dp);
    let entries = (w + dp) as i64;
    // SAFETY: the pixel slices have dp lanes, the window dp entries, every emitted entry
    // is checked to lie inside `rb`; this function runs with AVX-512 BW.
    unsafe {
        let iota = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
        let none = _mm512_set1_epi32(-1);
        let groups = dp / 16;
        let wp = window.as_mut_ptr();
        // lanes lo..hi of group g as a mask; interior pixels (0..range) from a table
        let mask = |g: usize, lo: usize, hi: usize| -> __mmask16 {
            let bits = |n: usize| -> u32 { (1u32 << n.saturating_sub(16 * g).min(16)) - 1 };
            (bits(hi) & !bits(lo)) as __mmask16
        };
        let threshold = p.ambiguous_threshold();
        let mut full = [0 as __mmask16; 64];
        for (g, f) in full.iter_mut().enumerate().take(groups) {
            *f = mask(g, 0, p.range);
        }
        for x in 0..w {
            let (lo, hi) = valid_lanes(x as i64, w as i64, p.min_d, p.range);
            let sx = &s[x * dp..(x + 1) * dp];
            // the right pixel leaving the window, (x − 1) − min_d − (dp − 1), is complete:
            // entry x − min_d
            let leaving = x as i64 - md;
            if (0..entries).contains(&leaving) {
                rb[leaving as usize] = *wp.add(dp - 1);
            }
            for g in (0..groups).rev() {
                let old = _mm512_loadu_si512(wp.add(16 * g) as *const __m512i);
                let below = if g > 0 {
                    _mm512_loadu_si512(wp.add(16 * g - 16) as *const __m512i)
                } else {
                    none
                };
                // lane i: old lane i − 1 (lane 0: the group below's last lane)
                let shifted = _mm512_alignr_epi32(old, below, 15);
                let cost = _mm512_cvtepu16_epi32(_mm256_loadu_si256(
                    sx.as_ptr().add(16 * g) as *const __m256i
                ));
                let keys = _mm512_or_si512(
                    _mm512_slli_epi32(cost, 16),
                    _mm512_add_epi32(iota, _mm512_set1_epi32(16 * g as i32)),
                );
                let valid = if lo == 0 && hi == p.range && g < 64 {
                    full[g]
                } else {
                    mask(g, lo, hi)
                };
                let new = _mm512_mask_min_epu32(shifted, valid, shifted, keys);
                _mm512_storeu_si512(wp.add(16 * g) as *mut __m512i, new);
            }
            out[x] = if lo == hi {
                INVALID_CODE
            } else {
                code_of(p, sx, &winner_avx512(sx, &threshold), (lo, hi))
            };
        }
    }
    // the window as the last pixel left it: right pixel w − 1 − min_d − j at entry
    // w − 1 − min_d − j + dp
    let last = w as i64 - 1 - md + dp as i64;
    for (j, &v) in window.iter().enumerate() {
        let at = last - j as i64;
        if (0..entries).contains(&at) {
            rb[at as usize] = v;
        }
    }
    // SAFETY: this function runs with AVX-512 BW.
    unsafe { lr_check_avx512(p, out, right_best) }
}

/// The winner of a pixel whose lanes `0..range` are all valid (the AVX-512 form of
/// [`winner_scalar`] without the right image's keys): lanes beyond the range hold costs
/// above any valid one. Uniqueness is one compare against the largest ambiguous cost.
#[inline(always)]
unsafe fn winner_avx512(sx: &[u16], threshold: impl Fn(u16) -> u16) -> Winner {
    // SAFETY (whole body): sx has a multiple of 32 lanes; reached from AVX-512 BW entry
    // points only.
    unsafe {
        let ptr = sx.as_ptr();
        let nv = sx.len() / 32;
        let load = |k: usize| _mm512_loadu_si512(ptr.add(32 * k) as *const __m512i);
        let mut m = load(0);
        for k in 1..nv {
            m = _mm512_min_epu16(m, load(k));
        }
        let min = hmin_u16(m);
        let vmin = _mm512_set1_epi16(min as i16);
        // the first lane at the minimum (no early exit: its branch would mispredict)
        let mut best = 0;
        for k in (0..nv).rev() {
            let mask = _mm512_cmpeq_epu16_mask(load(k), vmin);
            best = if mask != 0 {
                32 * k + mask.trailing_zeros() as usize
            } else {
                best
            };
        }
        let vt = _mm512_set1_epi16(threshold(min) as i16);
        let mut ambiguous = 0u64;
        for k in 0..nv {
            let hits = u64::from(_mm512_cmple_epu16_mask(load(k), vt));
            // lanes best − 1 ..= best + 1 of this vector: bits sh − 1 ..= sh + 1 of
            // (0b111 << sh) >> 2, sh = best + 1 − 32k (out of 0..64: none)
            let sh = (best + 1).wrapping_sub(32 * k) as u32;
            let near = (0b111u64.checked_shl(sh).unwrap_or(0) >> 2) & 0xFFFF_FFFF;
            ambiguous |= hits & !near;
        }
        let unique = ambiguous == 0;
        Winner { best, min, unique }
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

/// [`super::wta::finish_row`]'s left-right check, 16 pixels at a time: the right
/// winners of a pixel's floor and ceiling disparity are two gathers (lanes whose right
/// pixel is outside the image gather nothing and do not reject, as the scalar check).
#[target_feature(enable = "avx512f,avx512bw,avx2")]
unsafe fn lr_check_avx512(p: &WtaParams, out: &mut [i16], right_best: &[u32]) {
    if p.lr_max_diff < 0 {
        return;
    }
    let w = out.len();
    // the codes' floor and ceiling by shifts
    const SHIFT: u32 = SUBPIXEL_SCALE.trailing_zeros();
    const _: () = assert!(1 << SHIFT == SUBPIXEL_SCALE);
    assert!(right_best.len() >= w + p.dp && w + p.dp < i32::MAX as usize);
    // SAFETY (whole body): loads and stores are masked to 0..w; a gathered entry is
    // xr + dp with 0 <= xr < w, inside `right_best`; runs with AVX-512 BW.
    unsafe {
        let iota = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
        let (vw, vdp) = (_mm512_set1_epi32(w as i32), _mm512_set1_epi32(p.dp as i32));
        let none = _mm512_set1_epi32(-1);
        let invalid = _mm512_set1_epi32(i32::from(INVALID_CODE));
        let (min_d, max_diff) = (_mm512_set1_epi32(p.min_d), _mm512_set1_epi32(p.lr_max_diff));
        let low = _mm512_set1_epi32(0xFFFF);
        let rb = right_best.as_ptr();
        let fails = |xv: __m512i, d: __m512i, m: __mmask16| -> __mmask16 {
            let xr = _mm512_sub_epi32(xv, d);
            // 0 <= xr < w as one unsigned compare
            let inside = _mm512_mask_cmplt_epu32_mask(m, xr, vw);
            let key = _mm512_mask_i32gather_epi32::<4>(
                none,
                inside,
                _mm512_add_epi32(xr, vdp),
                rb as *const _,
            );
            let has = _mm512_mask_cmpneq_epi32_mask(inside, key, none);
            let dr = _mm512_add_epi32(_mm512_and_si512(key, low), min_d);
            let diff = _mm512_abs_epi32(_mm512_sub_epi32(dr, d));
            _mm512_mask_cmpgt_epi32_mask(has, diff, max_diff)
        };
        for x0 in (0..w).step_by(16) {
            let n = (w - x0).min(16);
            let m: __mmask16 = if n == 16 { 0xFFFF } else { (1 << n) - 1 };
            let at = out.as_mut_ptr().add(x0);
            let codes = _mm512_cvtepi16_epi32(_mm256_maskz_loadu_epi16(m, at as *const _));
            let valid = _mm512_mask_cmpneq_epi32_mask(m, codes, invalid);
            let d_floor = _mm512_srai_epi32::<SHIFT>(codes);
            let d_ceil = _mm512_srai_epi32::<SHIFT>(_mm512_add_epi32(
                codes,
                _mm512_set1_epi32(SUBPIXEL_SCALE - 1),
            ));
            let xv = _mm512_add_epi32(iota, _mm512_set1_epi32(x0 as i32));
            let f = fails(xv, d_floor, valid);
            let reject = fails(xv, d_ceil, f);
            if reject != 0 {
                let v = _mm512_mask_mov_epi32(codes, reject, invalid);
                _mm512_mask_cvtepi32_storeu_epi16(at as *mut _, m, v);
            }
        }
    }
}
