//! The x86_64 [`Lanes`]: AVX2 (32 u8 lanes) and AVX-512 BW (64).
use std::arch::x86_64::*;

use super::lanes::Lanes;

/// The minimum of 16 bytes: pairwise min into zero-extended u16 lanes, then minpos.
#[inline(always)]
fn hmin16(x: __m128i) -> u8 {
    // SAFETY: SSE4.1, present wherever the AVX2 / AVX-512 entry points run.
    unsafe {
        let m = _mm_min_epu8(x, _mm_srli_epi16(x, 8));
        let m = _mm_and_si128(m, _mm_set1_epi16(0xFF));
        _mm_extract_epi16(_mm_minpos_epu16(m), 0) as u8
    }
}

/// AVX2: 32 lanes. Only used inside `#[target_feature(enable = "avx2")]` functions.
pub(crate) struct Avx2;

impl Lanes for Avx2 {
    const N: usize = 32;
    type V = __m256i;
    #[inline(always)]
    unsafe fn load(p: *const u8) -> __m256i {
        // SAFETY: the caller guarantees 32 readable lanes and runs with AVX2.
        unsafe { _mm256_loadu_si256(p as *const __m256i) }
    }
    #[inline(always)]
    unsafe fn store(p: *mut u8, v: __m256i) {
        // SAFETY: the caller guarantees 32 writable lanes and runs with AVX2.
        unsafe { _mm256_storeu_si256(p as *mut __m256i, v) }
    }
    #[inline(always)]
    fn splat(x: u8) -> __m256i {
        // SAFETY: reached only from AVX2 entry points (see the type's comment).
        unsafe { _mm256_set1_epi8(x as i8) }
    }
    #[inline(always)]
    fn min(a: __m256i, b: __m256i) -> __m256i {
        // SAFETY: as `splat`.
        unsafe { _mm256_min_epu8(a, b) }
    }
    #[inline(always)]
    fn adds(a: __m256i, b: __m256i) -> __m256i {
        // SAFETY: as `splat`.
        unsafe { _mm256_adds_epu8(a, b) }
    }
    #[inline(always)]
    fn sub(a: __m256i, b: __m256i) -> __m256i {
        // SAFETY: as `splat`.
        unsafe { _mm256_sub_epi8(a, b) }
    }
    #[inline(always)]
    fn hmin(v: __m256i) -> u8 {
        // SAFETY: as `splat`.
        unsafe {
            hmin16(_mm_min_epu8(
                _mm256_castsi256_si128(v),
                _mm256_extracti128_si256(v, 1),
            ))
        }
    }
    #[inline(always)]
    fn shift_up(a: __m256i, lower: __m256i) -> __m256i {
        // SAFETY: as `splat`. [lower.hi, a.lo] then each 128-bit lane shifted in by one byte
        unsafe { _mm256_alignr_epi8(a, _mm256_permute2x128_si256(lower, a, 0x21), 15) }
    }
    #[inline(always)]
    fn shift_down(a: __m256i, upper: __m256i) -> __m256i {
        // SAFETY: as `splat`. [a.hi, upper.lo] then each 128-bit lane shifted out by one byte
        unsafe { _mm256_alignr_epi8(_mm256_permute2x128_si256(a, upper, 0x21), a, 1) }
    }
    type Acc = (__m256i, __m256i);
    #[inline(always)]
    unsafe fn acc_load(p: *const u16) -> Self::Acc {
        // SAFETY: the caller guarantees 32 u16 lanes unless null, and runs with AVX2.
        unsafe {
            if p.is_null() {
                (_mm256_setzero_si256(), _mm256_setzero_si256())
            } else {
                (
                    _mm256_loadu_si256(p as *const __m256i),
                    _mm256_loadu_si256(p.add(16) as *const __m256i),
                )
            }
        }
    }
    #[inline(always)]
    fn acc_add(acc: Self::Acc, v: __m256i) -> Self::Acc {
        // SAFETY: as `splat`.
        unsafe {
            let lo = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v));
            let hi = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(v, 1));
            (_mm256_add_epi16(acc.0, lo), _mm256_add_epi16(acc.1, hi))
        }
    }
    #[inline(always)]
    unsafe fn acc_store(p: *mut u16, acc: Self::Acc) {
        // SAFETY: the caller guarantees 32 writable u16 lanes and runs with AVX2.
        unsafe {
            _mm256_storeu_si256(p as *mut __m256i, acc.0);
            _mm256_storeu_si256(p.add(16) as *mut __m256i, acc.1);
        }
    }
}

/// AVX-512 BW: 64 lanes. Only used inside `#[target_feature(enable = "avx512bw")]`
/// functions.
pub(crate) struct Avx512;

impl Lanes for Avx512 {
    const N: usize = 64;
    type V = __m512i;
    #[inline(always)]
    unsafe fn load(p: *const u8) -> __m512i {
        // SAFETY: the caller guarantees 64 readable lanes and runs with AVX-512 BW.
        unsafe { _mm512_loadu_si512(p as *const __m512i) }
    }
    #[inline(always)]
    unsafe fn store(p: *mut u8, v: __m512i) {
        // SAFETY: the caller guarantees 64 writable lanes and runs with AVX-512 BW.
        unsafe { _mm512_storeu_si512(p as *mut __m512i, v) }
    }
    #[inline(always)]
    fn splat(x: u8) -> __m512i {
        // SAFETY: reached only from AVX-512 BW entry points (see the type's comment).
        unsafe { _mm512_set1_epi8(x as i8) }
    }
    #[inline(always)]
    fn min(a: __m512i, b: __m512i) -> __m512i {
        // SAFETY: as `splat`.
        unsafe { _mm512_min_epu8(a, b) }
    }
    #[inline(always)]
    fn adds(a: __m512i, b: __m512i) -> __m512i {
        // SAFETY: as `splat`.
        unsafe { _mm512_adds_epu8(a, b) }
    }
    #[inline(always)]
    fn sub(a: __m512i, b: __m512i) -> __m512i {
        // SAFETY: as `splat`.
        unsafe { _mm512_sub_epi8(a, b) }
    }
    #[inline(always)]
    fn hmin(v: __m512i) -> u8 {
        // SAFETY: as `splat`.
        unsafe {
            let a = _mm256_min_epu8(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
            hmin16(_mm_min_epu8(
                _mm256_castsi256_si128(a),
                _mm256_extracti128_si256(a, 1),
            ))
        }
    }
    #[inline(always)]
    fn shift_up(a: __m512i, lower: __m512i) -> __m512i {
        // SAFETY: as `splat`. Each 128-bit lane gets the one below it (lower's top lane
        // for lane 0), then shifts one byte in from it.
        unsafe { _mm512_alignr_epi8(a, _mm512_alignr_epi64(a, lower, 6), 15) }
    }
    #[inline(always)]
    fn shift_down(a: __m512i, upper: __m512i) -> __m512i {
        // SAFETY: as `splat`. Each 128-bit lane gets the one above it (upper's lane 0
        // for the top lane), then shifts one byte out towards it.
        unsafe { _mm512_alignr_epi8(_mm512_alignr_epi64(upper, a, 2), a, 1) }
    }
    #[inline(always)]
    unsafe fn neighbours(
        p: *const u8,
        k: usize,
        dp: usize,
        same: __m512i,
        sentinel: __m512i,
        settled: bool,
    ) -> (__m512i, __m512i) {
        // SAFETY: the caller guarantees the slot; the masked loads leave out the lane
        // before the slot and the lane after it (no access there), and run with AVX-512 BW.
        unsafe {
            if settled {
                let first: u64 = if k == 0 { !1 } else { u64::MAX };
                let last: u64 = if k + 64 == dp { !(1 << 63) } else { u64::MAX };
                let lower = _mm512_mask_loadu_epi8(sentinel, first, p.wrapping_sub(1) as *const i8);
                let upper = _mm512_mask_loadu_epi8(sentinel, last, p.wrapping_add(1) as *const i8);
                return (lower, upper);
            }
            let lower = if k == 0 {
                sentinel
            } else {
                Self::load(p.sub(64))
            };
            let upper = if k + 64 == dp {
                sentinel
            } else {
                Self::load(p.add(64))
            };
            (Self::shift_up(same, lower), Self::shift_down(same, upper))
        }
    }
    type Acc = (__m512i, __m512i);
    #[inline(always)]
    unsafe fn acc_load(p: *const u16) -> Self::Acc {
        // SAFETY: the caller guarantees 64 u16 lanes unless null, and runs with AVX-512.
        unsafe {
            if p.is_null() {
                (_mm512_setzero_si512(), _mm512_setzero_si512())
            } else {
                (
                    _mm512_loadu_si512(p as *const __m512i),
                    _mm512_loadu_si512(p.add(32) as *const __m512i),
                )
            }
        }
    }
    #[inline(always)]
    fn acc_add(acc: Self::Acc, v: __m512i) -> Self::Acc {
        // SAFETY: as `splat`.
        unsafe {
            let lo = _mm512_cvtepu8_epi16(_mm512_castsi512_si256(v));
            let hi = _mm512_cvtepu8_epi16(_mm512_extracti64x4_epi64(v, 1));
            (_mm512_add_epi16(acc.0, lo), _mm512_add_epi16(acc.1, hi))
        }
    }
    #[inline(always)]
    unsafe fn acc_store(p: *mut u16, acc: Self::Acc) {
        // SAFETY: the caller guarantees 64 writable u16 lanes and runs with AVX-512.
        unsafe {
            _mm512_storeu_si512(p as *mut __m512i, acc.0);
            _mm512_storeu_si512(p.add(32) as *mut __m512i, acc.1);
        }
    }
}
