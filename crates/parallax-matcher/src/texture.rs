//! Texture of a pixel: |prefiltered - cap| summed over the correlation window, kept as
//! running column sums per band (the texture filter) and read per pixel by edge
//! refinement.

use crate::geometry::Geometry;

/// |prefiltered - cap| summed over the window: the texture of a pixel.
#[inline]
pub(crate) fn texture_value(v: u8, cap: u8) -> u16 {
    u16::from(v.abs_diff(cap))
}

/// Updates the column texture sums by one row and writes the row's window texture.
pub(crate) fn texture_row(
    g: &Geometry,
    cap: u8,
    lnew: &[u8],
    lold: &[u8],
    htex: &mut [u16],
    tex: &mut [u16],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was just detected.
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
