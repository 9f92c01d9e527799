//! Sliding-window maximum and minimum in O(1) per cell whatever the window
//! (van Herk / Gil-Werman), applied separably (rows, then columns).

/// Reusable buffers of the van Herk / Gil-Werman passes.
#[derive(Clone, Debug, Default)]
pub(crate) struct SlidingBuffers {
    padded: Vec<f32>,
    prefix: Vec<f32>,
    suffix: Vec<f32>,
    line: Vec<f32>,
    line_out: Vec<f32>,
    tmp: Vec<f32>,
}

/// `out[i] = op(a[i−r ..= i+r])`, the window clipped to the array, `identity` the
/// neutral element of `op` (−∞ for max, +∞ for min). Three `op`s per element.
fn sliding_1d(
    a: &[f32],
    r: usize,
    identity: f32,
    op: fn(f32, f32) -> f32,
    buf: &mut SlidingBuffers,
    out: &mut [f32],
) {
    let n = a.len();
    let w = 2 * r + 1;
    let m = n + 2 * r;
    buf.padded.clear();
    buf.padded.resize(m, identity);
    buf.padded[r..r + n].copy_from_slice(a);
    buf.prefix.clear();
    buf.prefix.resize(m, identity);
    buf.suffix.clear();
    buf.suffix.resize(m, identity);
    let p = &buf.padded;
    // Blocks of w: running op forwards (prefix) and backwards (suffix) within each block.
    for start in (0..m).step_by(w) {
        let end = (start + w).min(m);
        let mut acc = identity;
        for (slot, &v) in buf.prefix[start..end].iter_mut().zip(&p[start..end]) {
            acc = op(acc, v);
            *slot = acc;
        }
        acc = identity;
        for (slot, &v) in buf.suffix[start..end].iter_mut().zip(&p[start..end]).rev() {
            acc = op(acc, v);
            *slot = acc;
        }
    }
    for (i, o) in out.iter_mut().enumerate().take(n) {
        *o = op(buf.suffix[i], buf.prefix[i + w - 1]);
    }
}

/// Square-window (side `2r + 1`) max or min of a `cols × rows` raster into `out`.
pub(crate) fn sliding_2d(
    src: &[f32],
    cols: usize,
    rows: usize,
    r: usize,
    take_max: bool,
    buf: &mut SlidingBuffers,
    out: &mut [f32],
) {
    let (identity, op): (f32, fn(f32, f32) -> f32) = if take_max {
        (f32::NEG_INFINITY, f32::max)
    } else {
        (f32::INFINITY, f32::min)
    };
    let mut tmp = std::mem::take(&mut buf.tmp);
    tmp.clear();
    tmp.resize(cols * rows, identity);
    for (row_in, row_out) in src.chunks_exact(cols).zip(tmp.chunks_exact_mut(cols)) {
        sliding_1d(row_in, r, identity, op, buf, row_out);
    }
    let mut line = std::mem::take(&mut buf.line);
    let mut line_out = std::mem::take(&mut buf.line_out);
    line.resize(rows, identity);
    line_out.resize(rows, identity);
    for c in 0..cols {
        for (y, v) in line.iter_mut().enumerate() {
            *v = tmp[y * cols + c];
        }
        sliding_1d(&line, r, identity, op, buf, &mut line_out);
        for (y, v) in line_out.iter().enumerate() {
            out[y * cols + c] = *v;
        }
    }
    buf.tmp = tmp;
    buf.line = line;
    buf.line_out = line_out;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(src: &[f32], cols: usize, rows: usize, r: usize, take_max: bool) -> Vec<f32> {
        let mut out = vec![0.0; cols * rows];
        for y in 0..rows {
            for x in 0..cols {
                let mut acc = if take_max {
                    f32::NEG_INFINITY
                } else {
                    f32::INFINITY
                };
                for yy in y.saturating_sub(r)..=(y + r).min(rows - 1) {
                    for xx in x.saturating_sub(r)..=(x + r).min(cols - 1) {
                        let v = src[yy * cols + xx];
                        acc = if take_max { acc.max(v) } else { acc.min(v) };
                    }
                }
                out[y * cols + x] = acc;
            }
        }
        out
    }

    #[test]
    fn van_herk_matches_brute_force_for_every_radius() {
        let (cols, rows) = (13, 7);
        // A deterministic pseudo-random raster with some "no data" cells.
        let mut state = 12345u32;
        let src: Vec<f32> = (0..cols * rows)
            .map(|i| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                if i % 5 == 0 {
                    f32::NEG_INFINITY
                } else {
                    (state >> 8) as f32 / 65536.0
                }
            })
            .collect();
        let mut buf = SlidingBuffers::default();
        for r in 0..9 {
            for take_max in [true, false] {
                let mut out = vec![0.0; cols * rows];
                sliding_2d(&src, cols, rows, r, take_max, &mut buf, &mut out);
                assert_eq!(
                    out,
                    brute(&src, cols, rows, r, take_max),
                    "r={r} max={take_max}"
                );
            }
        }
    }
}
