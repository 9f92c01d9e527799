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
    let rad = g.radius;
    for (c, h) in htex.iter_mut().enumerate() {
        let i = g.pad - rad + c;
        *h = h
            .wrapping_add(texture_value(lnew[i], cap))
            .wrapping_sub(texture_value(lold[i], cap));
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
