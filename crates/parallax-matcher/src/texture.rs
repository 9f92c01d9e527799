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
    let mut sum: u16 = htex[..2 * rad].iter().fold(0, |a, &b| a.wrapping_add(b));
    for (x, t) in tex.iter_mut().enumerate().take(g.width) {
        sum = sum.wrapping_add(htex[x + 2 * rad]);
        *t = sum;
        sum = sum.wrapping_sub(htex[x]);
    }
}

/// Adds one row to the column texture sums (band start).
pub(crate) fn texture_add_row(g: &Geometry, cap: u8, l: &[u8], htex: &mut [u16]) {
    for (c, h) in htex.iter_mut().enumerate() {
        *h = h.wrapping_add(texture_value(l[g.pad - g.radius + c], cap));
    }
}
