//! Texture of a pixel: |prefiltered - cap| summed over the correlation window, kept as
//! running column sums per band (the texture filter) and read per pixel by edge
//! refinement.

use crate::geometry::Geometry;
use crate::simd::{Simd, StagePath};

/// |prefiltered - cap| summed over the window: the texture of a pixel.
#[inline]
pub(crate) fn texture_value(v: u8, cap: u8) -> u16 {
    u16::from(v.abs_diff(cap))
}

/// Updates the column texture sums by one row and writes the row's window texture.
pub(crate) fn texture_row(
    simd: Simd,
    g: &Geometry,
    cap: u8,
    lnew: &[u8],
    lold: &[u8],
    htex: &mut [u16],
    tex: &mut [u16],
) {
    #[cfg(target_arch = "x86_64")]
    if simd.stage_path() == StagePath::Avx2 {
        // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2.
        unsafe { texture_row_avx2(g, cap, lnew, lold, htex, tex) };
        return;
    }
    texture_row_body(g, cap, lnew, lold, htex, tex);
}

/// [`texture_row`] compiled for AVX2 (the same code, vectorised 16 sums wide).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn texture_row_avx2(
    g: &Geometry,
    cap: u8,
    lnew: &[u8],
    lold: &[u8],
    htex: &mut [u16],
    tex: &mut [u16],
) {
    texture_row_body(g, cap, lnew, lold, htex, tex);
}

#[inline(always)]
fn texture_row_body(
    g: &Geometry,
    cap: u8,
    lnew: &[u8],
    lold: &[u8],
    htex: &mut [u16],
    tex: &mut [u16],
) {
    let rad = g.radius;
    let cols = htex.len();
    let (ln, lo) = (&lnew[g.pad - rad..][..cols], &lold[g.pad - rad..][..cols]);
    for ((h, &n), &o) in htex.iter_mut().zip(ln).zip(lo) {
        *h = h
            .wrapping_add(texture_value(n, cap))
            .wrapping_sub(texture_value(o, cap));
    }
    // tex[x] = htex[x] + ... + htex[x + 2r] (wrapping, so in any order): one pass per
    // window column, which vectorises, instead of a running sum, which cannot
    let w = g.width;
    let tex = &mut tex[..w];
    tex.copy_from_slice(&htex[..w]);
    for k in 1..=2 * rad {
        for (t, &h) in tex.iter_mut().zip(&htex[k..k + w]) {
            *t = t.wrapping_add(h);
        }
    }
}

/// Adds one row to the column texture sums (band start).
pub(crate) fn texture_add_row(g: &Geometry, cap: u8, l: &[u8], htex: &mut [u16]) {
    for (c, h) in htex.iter_mut().enumerate() {
        *h = h.wrapping_add(texture_value(l[g.pad - g.radius + c], cap));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The texture sums of every choice equal the portable body's, row after row.
    #[test]
    fn texture_rows_equal_for_every_choice() {
        let g = Geometry::new(45, 3, 0, 16);
        let mut seed = 0x9E37_79B9u32;
        let mut rows: Vec<Vec<u8>> = Vec::new();
        for _ in 0..12 {
            rows.push(
                (0..g.stride())
                    .map(|_| {
                        seed ^= seed << 13;
                        seed ^= seed >> 17;
                        seed ^= seed << 5;
                        (seed % 63) as u8
                    })
                    .collect(),
            );
        }
        let run = |simd: Option<Simd>| {
            let mut htex = vec![0u16; g.columns()];
            let mut tex = vec![0u16; g.width];
            let mut all = Vec::new();
            for y in 7..rows.len() {
                let (n, o) = (&rows[y], &rows[y - 7]);
                match simd {
                    Some(s) => texture_row(s, &g, 31, n, o, &mut htex, &mut tex),
                    None => texture_row_body(&g, 31, n, o, &mut htex, &mut tex),
                }
                all.extend_from_slice(&tex);
            }
            all
        };
        let want = run(None);
        assert!(want.iter().any(|&t| t != 0));
        for simd in [Simd::Scalar, Simd::Portable, Simd::detect()] {
            assert_eq!(run(Some(simd)), want, "{simd:?}");
        }
    }
}
