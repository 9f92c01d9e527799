//! The one place that turns a [`Simd`] choice into a kernel call: census, cost row,
//! path pass and decision. Buffer sizes are asserted here, so the vector code may index
//! without bounds checks; the matcher checked the CPU when it chose the instruction set.

use std::ops::Range;
use std::sync::OnceLock;

use parallax_image::GrayImage;

use super::aggregate::{self, Horizontal, RowCtx};
use super::buffers::PathRow;
use super::census::census_rows;
use super::cost::{self, CostInputs, CostScratch};
use super::lanes::{Portable, Scalar};
use super::wta::{decide_row_with, winner_scalar, WtaParams};
use crate::simd::Simd;

pub(crate) fn census(
    simd: Simd,
    img: &GrayImage,
    rows: Range<usize>,
    rad: (usize, usize),
    out: &mut [u64],
    pad: &mut Vec<u8>,
    plane: &mut Vec<u8>,
) {
    assert!(out.len() >= rows.len() * img.width() && rows.end <= img.height());
    match simd {
        // SAFETY: the matcher checked this CPU runs `simd`.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { super::x86::census_avx512(img, rows, rad, out, pad, plane) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { super::x86::census_avx2(img, rows, rad, out, pad, plane) },
        _ => census_rows(img, rows, rad, out, pad, plane),
    }
}

/// Whether this CPU has AVX-512 VPOPCNTDQ and VBMI (not part of the `Avx512` level:
/// Skylake-X and Cascade Lake lack them and use the scalar popcount).
#[cfg(target_arch = "x86_64")]
fn has_vpopcntdq() -> bool {
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx512vpopcntdq")
            && std::arch::is_x86_feature_detected!("avx512vbmi")
    })
}

pub(crate) fn cost_row(
    simd: Simd,
    inputs: &CostInputs<'_>,
    min_d: i32,
    range: usize,
    dp: usize,
    cost: &mut [u8],
    scratch: &mut CostScratch,
) {
    let w = inputs.census_l.len();
    assert!(inputs.census_r.len() == w && cost.len() >= w * dp && range <= dp);
    assert!(inputs.grad_weight == 0 || (inputs.grad_l.len() == w && inputs.grad_r.len() == w));
    match simd {
        // SAFETY: AVX-512 BW checked by the matcher, VPOPCNTDQ just above.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 if has_vpopcntdq() => unsafe {
            super::x86::cost_row_avx512(inputs, min_d, range, dp, cost, scratch)
        },
        // SAFETY: every x86_64 CPU with SSE4.1 or newer has popcnt.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 | Simd::Avx2 | Simd::Sse41 => unsafe {
            super::x86::cost_row_popcnt(inputs, min_d, range, dp, cost)
        },
        _ => {
            let _ = scratch;
            cost::cost_row(inputs, min_d, range, dp, cost)
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn row_pass(
    simd: Simd,
    ctx: &RowCtx<'_>,
    prev: Option<[&PathRow; 3]>,
    cur: [&mut PathRow; 3],
    lr: &mut [u8],
    s_in: Option<&[u16]>,
    s_out: &mut [u16],
    horizontal: Horizontal,
) {
    let n = ctx.width * ctx.dp;
    assert!(ctx.cost.len() >= n && s_out.len() >= n && s_in.is_none_or(|s| s.len() >= n));
    assert!(ctx.dp.is_multiple_of(32));
    assert!(ctx.zero.len() == ctx.dp && lr.len() == 4 * ctx.dp);
    assert!(cur.iter().all(|r| r.fits(ctx.width, ctx.dp)));
    assert!(prev.is_none_or(|p| p.iter().all(|r| r.fits(ctx.width, ctx.dp))));
    // SAFETY (all arms): sizes asserted above; the vector arms run only when the matcher
    // found the instruction set on this CPU.
    match simd {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 if ctx.dp.is_multiple_of(64) => unsafe {
            super::x86::row_pass_avx512(ctx, prev, cur, lr, s_in, s_out, horizontal)
        },
        // AVX-512 machines have AVX2: a range padded to 32 lanes runs in its registers
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe {
            super::x86::row_pass_avx2_vl(ctx, prev, cur, lr, s_in, s_out, horizontal)
        },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe {
            super::x86::row_pass_avx2(ctx, prev, cur, lr, s_in, s_out, horizontal)
        },
        Simd::Scalar => unsafe {
            aggregate::row_pass::<Scalar>(ctx, prev, cur, lr, s_in, s_out, horizontal)
        },
        _ => unsafe {
            aggregate::row_pass::<Portable>(ctx, prev, cur, lr, s_in, s_out, horizontal)
        },
    }
}

pub(crate) fn decide_row(
    simd: Simd,
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
) {
    assert!(s.len() >= out.len() * p.dp && p.range <= p.dp);
    match simd {
        // SAFETY: the matcher checked this CPU runs `simd`.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { super::x86::decide_row_avx512(p, s, out, right_best) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { super::x86::decide_row_avx2(p, s, out, right_best) },
        _ => decide_row_with(p, s, out, right_best, |sx, x, rb| {
            winner_scalar(p, sx, x, (0, p.range), rb)
        }),
    }
}
