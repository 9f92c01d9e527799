//! 3x3 median of the disparity codes (OpenCV StereoSGBM filters its map the same way):
//! removes single-pixel outliers before the speckle filter. Invalid codes are the
//! smallest value, so a pixel with five or more invalid neighbours becomes invalid.

/// Filters `codes` (`width x rows`) in place; edge rows and columns use their nearest
/// neighbours (replication). `scratch` holds a copy.
pub(crate) fn median_3x3(codes: &mut [i16], width: usize, rows: usize, scratch: &mut Vec<i16>) {
    if width < 3 || rows < 3 {
        return;
    }
    scratch.clear();
    scratch.extend_from_slice(&codes[..width * rows]);
    let src = &scratch[..];
    for y in 0..rows {
        let (ya, yb) = (y.saturating_sub(1), (y + 1).min(rows - 1));
        let (ra, rb, rc) = (
            &src[ya * width..][..width],
            &src[y * width..][..width],
            &src[yb * width..][..width],
        );
        let out = &mut codes[y * width..][..width];
        for x in 0..width {
            let (xa, xb) = (x.saturating_sub(1), (x + 1).min(width - 1));
            let mut v = [
                ra[xa], ra[x], ra[xb], rb[xa], rb[x], rb[xb], rc[xa], rc[x], rc[xb],
            ];
            out[x] = median9(&mut v);
        }
    }
}

/// Median of nine by a fixed exchange network (Paeth's 19 comparisons).
#[inline(always)]
fn median9(p: &mut [i16; 9]) -> i16 {
    let mut s = |a: usize, b: usize| {
        if p[a] > p[b] {
            p.swap(a, b);
        }
    };
    s(1, 2);
    s(4, 5);
    s(7, 8);
    s(0, 1);
    s(3, 4);
    s(6, 7);
    s(1, 2);
    s(4, 5);
    s(7, 8);
    s(0, 3);
    s(5, 8);
    s(4, 7);
    s(3, 6);
    s(1, 4);
    s(2, 5);
    s(4, 7);
    s(4, 2);
    s(6, 4);
    s(4, 2);
    p[4]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median9_is_the_middle_value() {
        let mut seed = 12345u32;
        for _ in 0..2000 {
            let mut v = [0i16; 9];
            for e in &mut v {
                seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
                *e = (seed >> 20) as i16 - 2048;
            }
            let mut sorted = v;
            sorted.sort();
            assert_eq!(median9(&mut v), sorted[4]);
        }
    }

    #[test]
    fn an_isolated_outlier_is_removed() {
        let mut c = vec![80i16; 25];
        c[12] = 400;
        median_3x3(&mut c, 5, 5, &mut Vec::new());
        assert!(c.iter().all(|&v| v == 80));
    }
}
