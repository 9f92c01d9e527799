//! 3x3 median of the disparity codes (OpenCV StereoSGBM filters its map the same way):
//! removes single-pixel outliers before the speckle filter. Invalid codes are the
//! smallest value, so a pixel with five or more invalid neighbours becomes invalid.

/// Filters `codes` (`width x rows`) in place; edge rows and columns use their nearest
/// neighbours (replication). `scratch` holds a copy.
pub(crate) fn median_3x3(codes: &mut [i16], width: usize, rows: usize, scratch: &mut Vec<i16>) {
    // one or two rows are filtered too (their neighbours replicated, as at the image's
    // edges): a band of one row and its extra row must see what one band sees
    if width < 3 || rows == 0 {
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
        // inner columns a block of pixels at a time (the exchange network as lane-wise
        // min/max, which the compiler vectorises); the rest one at a time
        let mut x = 1;
        while x + BLOCK < width {
            let mut v: [[i16; BLOCK]; 9] = [[0; BLOCK]; 9];
            for (i, row) in [ra, rb, rc].into_iter().enumerate() {
                for dx in 0..3 {
                    v[3 * i + dx].copy_from_slice(&row[x + dx - 1..][..BLOCK]);
                }
            }
            out[x..x + BLOCK].copy_from_slice(&median9_lanes(&mut v));
            x += BLOCK;
        }
        for x in (0..1).chain(x..width) {
            let (xa, xb) = (x.saturating_sub(1), (x + 1).min(width - 1));
            let mut v = [
                ra[xa], ra[x], ra[xb], rb[xa], rb[x], rb[xb], rc[xa], rc[x], rc[xb],
            ];
            out[x] = median9(&mut v);
        }
    }
}

/// Pixels per block of the vectorised median.
const BLOCK: usize = 32;

/// Paeth's exchange network for the median of nine: after these 19 compare-exchanges
/// (`a` gets the smaller), element 4 is the median.
const PAETH9: [(usize, usize); 19] = [
    (1, 2),
    (4, 5),
    (7, 8),
    (0, 1),
    (3, 4),
    (6, 7),
    (1, 2),
    (4, 5),
    (7, 8),
    (0, 3),
    (5, 8),
    (4, 7),
    (3, 6),
    (1, 4),
    (2, 5),
    (4, 7),
    (4, 2),
    (6, 4),
    (4, 2),
];

/// [`median9`] of `BLOCK` pixels at once: `p[i][lane]` is neighbour i of pixel `lane`.
#[inline(always)]
fn median9_lanes(p: &mut [[i16; BLOCK]; 9]) -> [i16; BLOCK] {
    let mut s = |a: usize, b: usize| {
        let (u, v) = (p[a], p[b]);
        p[a] = std::array::from_fn(|l| u[l].min(v[l]));
        p[b] = std::array::from_fn(|l| u[l].max(v[l]));
    };
    for &(a, b) in &PAETH9 {
        s(a, b);
    }
    p[4]
}

/// Median of nine by a fixed exchange network (Paeth's 19 comparisons).
#[inline(always)]
fn median9(p: &mut [i16; 9]) -> i16 {
    let mut s = |a: usize, b: usize| {
        if p[a] > p[b] {
            p.swap(a, b);
        }
    };
    for &(a, b) in &PAETH9 {
        s(a, b);
    }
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
    fn the_blocked_median_equals_the_per_pixel_one() {
        let (w, h) = (75, 6);
        let mut seed = 777u32;
        let codes: Vec<i16> = (0..w * h)
            .map(|_| {
                seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
                (seed >> 22) as i16 - 512
            })
            .collect();
        let mut got = codes.clone();
        median_3x3(&mut got, w, h, &mut Vec::new());
        for y in 0..h {
            for x in 0..w {
                let at = |dx: i64, dy: i64| {
                    let xx = (x as i64 + dx).clamp(0, w as i64 - 1) as usize;
                    let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
                    codes[yy * w + xx]
                };
                let mut v: Vec<i16> = (-1..=1)
                    .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                    .map(|(dx, dy)| at(dx, dy))
                    .collect();
                v.sort();
                assert_eq!(got[y * w + x], v[4], "pixel {x},{y}");
            }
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
