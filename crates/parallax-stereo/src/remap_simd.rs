//! The bilinear remap loop of [`crate::RemapTable::apply`]: a scalar form and an AVX2 form
//! (eight pixels per step: two gathers, two `madd`s), chosen at run time; both compute
//! `((p00(32−fx) + p01 fx)(32−fy) + (p10(32−fx) + p11 fx) fy + 512) >> 10` exactly.

/// The tap of an output pixel without a source.
pub(crate) const NO_TAP: u32 = u32::MAX;

/// Remaps `src` (row stride `sw`) into `out` through `taps` / `fracs`; pixels without a
/// tap are left as they are. Every tap `t` satisfies `t + sw + 1 < src.len()`.
pub(crate) fn remap(taps: &[u32], fracs: &[u16], src: &[u8], sw: usize, out: &mut [u8]) {
    assert!(taps.len() == out.len() && fracs.len() == out.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present; the sizes were asserted and every tap is checked
        // against `src` before a gather reads it (see `remap_avx2`).
        unsafe { remap_avx2(taps, fracs, src, sw, out) };
        return;
    }
    remap_scalar(taps, fracs, src, sw, out);
}

/// The reference loop.
pub(crate) fn remap_scalar(taps: &[u32], fracs: &[u16], src: &[u8], sw: usize, out: &mut [u8]) {
    for (o, (&tap, &frac)) in out.iter_mut().zip(taps.iter().zip(fracs)) {
        if tap != NO_TAP {
            *o = pixel(src, sw, tap as usize, frac);
        }
    }
}

#[inline(always)]
fn pixel(src: &[u8], sw: usize, i: usize, frac: u16) -> u8 {
    let (fx, fy) = (u32::from(frac & 0xFF), u32::from(frac >> 8));
    let (a, b) = (&src[i..i + 2], &src[i + sw..i + sw + 2]);
    let top = u32::from(a[0]) * (32 - fx) + u32::from(a[1]) * fx;
    let bottom = u32::from(b[0]) * (32 - fx) + u32::from(b[1]) * fx;
    ((top * (32 - fy) + bottom * fy + 512) >> 10) as u8
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn remap_avx2(taps: &[u32], fracs: &[u16], src: &[u8], sw: usize, out: &mut [u8]) {
    use std::arch::x86_64::*;
    let n = out.len();
    // a 32-bit gather at t + sw reads up to t + sw + 3: only taps below this are gathered
    let safe_limit = src.len().saturating_sub(sw + 3);
    let mut k = 0;
    // SAFETY (block): loads of 8 taps / fracs and the 8-byte store stay inside the slices
    // (k + 8 <= n); gathers read only at taps checked below `safe_limit`.
    unsafe {
        let lo_byte = _mm256_set1_epi32(0xFF);
        let c32 = _mm256_set1_epi32(32);
        let none = _mm256_set1_epi32(NO_TAP as i32);
        // the gathers take their indices as i32: a tap at 2^31 or beyond goes to the scalar
        // loop too, so the limit is at most i32::MAX
        let limit = _mm256_set1_epi32(safe_limit.min(i32::MAX as usize) as i32);
        let pick = _mm256_setr_epi8(
            0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 4, 8, 12, -1, -1, -1,
            -1, -1, -1, -1, -1, -1, -1, -1, -1,
        );
        while k + 8 <= n {
            let t = _mm256_loadu_si256(taps.as_ptr().add(k) as *const __m256i);
            let missing = _mm256_cmpeq_epi32(t, none);
            let t_safe = _mm256_andnot_si256(missing, t);
            // scalar for a group that holds a tap too close to the end (t >= limit, unsigned:
            // max(t, limit) == t)
            let over = _mm256_cmpeq_epi32(_mm256_max_epu32(t_safe, limit), t_safe);
            if _mm256_movemask_epi8(over) != 0 {
                remap_scalar(
                    &taps[k..k + 8],
                    &fracs[k..k + 8],
                    src,
                    sw,
                    &mut out[k..k + 8],
                );
                k += 8;
                continue;
            }
            let f = _mm256_cvtepu16_epi32(_mm_loadu_si128(fracs.as_ptr().add(k) as *const __m128i));
            let fx = _mm256_and_si256(f, lo_byte);
            let fy = _mm256_srli_epi32(f, 8);
            // 16-bit weight pairs (32 - f, f)
            let wx = _mm256_or_si256(_mm256_sub_epi32(c32, fx), _mm256_slli_epi32(fx, 16));
            let wy = _mm256_or_si256(_mm256_sub_epi32(c32, fy), _mm256_slli_epi32(fy, 16));
            let base = src.as_ptr() as *const i32;
            let top = _mm256_i32gather_epi32::<1>(base, t_safe);
            let bottom =
                _mm256_i32gather_epi32::<1>(base.add(0).cast::<u8>().add(sw).cast(), t_safe);
            // bytes 0, 1 of each lane as 16-bit pairs (p0, p1)
            let pairs = |v: __m256i| {
                _mm256_or_si256(
                    _mm256_and_si256(v, lo_byte),
                    _mm256_slli_epi32(_mm256_and_si256(_mm256_srli_epi32(v, 8), lo_byte), 16),
                )
            };
            let h_top = _mm256_madd_epi16(pairs(top), wx);
            let h_bottom = _mm256_madd_epi16(pairs(bottom), wx);
            let tb = _mm256_or_si256(h_top, _mm256_slli_epi32(h_bottom, 16));
            let v = _mm256_srli_epi32(
                _mm256_add_epi32(_mm256_madd_epi16(tb, wy), _mm256_set1_epi32(512)),
                10,
            );
            let v = _mm256_andnot_si256(missing, v);
            // the low byte of each lane: 4 from each 128-bit half
            let packed = _mm256_shuffle_epi8(v, pick);
            let lo = _mm256_castsi256_si128(packed);
            let hi = _mm256_extracti128_si256(packed, 1);
            let eight = _mm_unpacklo_epi32(lo, hi);
            // pixels without a tap keep the output they had: their bytes of `eight` are 0,
            // and the old bytes are kept under the missing lanes' mask, packed as `v` was
            let packed_missing = _mm256_shuffle_epi8(missing, pick);
            let keep = _mm_unpacklo_epi32(
                _mm256_castsi256_si128(packed_missing),
                _mm256_extracti128_si256(packed_missing, 1),
            );
            let at = out.as_mut_ptr().add(k) as *mut __m128i;
            let old = _mm_loadl_epi64(at as *const __m128i);
            _mm_storel_epi64(at, _mm_or_si128(eight, _mm_and_si128(old, keep)));
            k += 8;
        }
    }
    remap_scalar(&taps[k..], &fracs[k..], src, sw, &mut out[k..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vector_loop_equals_the_scalar_loop() {
        let (sw, sh) = (37usize, 23usize);
        let src: Vec<u8> = (0..sw * sh).map(|i| (i * 7919 % 251) as u8).collect();
        let n = 1000;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        let taps: Vec<u32> = (0..n)
            .map(|_| {
                if next() % 9 == 0 {
                    NO_TAP
                } else {
                    ((next() % (sh - 1)) * sw + next() % (sw - 1)) as u32
                }
            })
            .collect();
        let fracs: Vec<u16> = (0..n)
            .map(|_| ((next() % 33) | (next() % 33) << 8) as u16)
            .collect();
        // pixels without a tap keep what the output held
        let mut a = vec![0x5Au8; n];
        let mut b = vec![0x5Au8; n];
        remap_scalar(&taps, &fracs, &src, sw, &mut a);
        remap(&taps, &fracs, &src, sw, &mut b);
        assert_eq!(a, b);
        assert!(a.iter().any(|&v| v != 0x5A));
        for (&t, &v) in taps.iter().zip(&b) {
            if t == NO_TAP {
                assert_eq!(v, 0x5A);
            }
        }
    }
}
