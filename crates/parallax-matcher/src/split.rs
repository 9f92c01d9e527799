//! Splitting rows into bands: the matcher's threads each take one band of a frame, and
//! the distributed engine gives one band to each host. Every output row depends only on
//! the rows near it, so any split gives the same disparities (after
//! [`crate::filter_speckles_seams`] at the band starts, for the speckle regions that cross
//! them); this is the one split both use (the threads of five-path semi-global matching
//! cut their bands by work instead: the first band has no context rows above it).

use std::ops::Range;

/// Band `i` of [`split_rows`]`(height, n)` (empty for `i >= n`).
pub fn row_band(height: usize, n: usize, i: usize) -> Range<usize> {
    let n = n.max(1);
    if i >= n {
        return height..height;
    }
    let (base, extra) = (height / n, height % n);
    let start = i * base + i.min(extra);
    start..start + base + usize::from(i < extra)
}

/// `n` contiguous bands covering `0..height`, as equal as possible (the first ones one row
/// longer when `height` is not a multiple of `n`). `n` = 0 is treated as 1.
pub fn split_rows(height: usize, n: usize) -> Vec<Range<usize>> {
    (0..n.max(1)).map(|i| row_band(height, n, i)).collect()
}

/// `data`, rows of `row_len` items, cut into the bands of [`split_rows`]`(rows, n)`: one
/// chunk per non-empty band, in order (allocates nothing). `row_len` must be > 0.
pub(crate) fn band_chunks_mut<T>(
    data: &mut [T],
    row_len: usize,
    n: usize,
) -> impl Iterator<Item = &mut [T]> {
    let (long, base) = band_parts(data.len() / row_len, row_len, n);
    let (a, b) = data.split_at_mut(long);
    a.chunks_mut((base + 1) * row_len)
        .chain(b.chunks_mut((base * row_len).max(1)))
}

/// For `rows` rows of `row_len` items in `n` bands: the items of the first bands, those one
/// row longer than the rest, and the rows of the rest (0: they are empty, and so is the
/// data after the first bands, which then gives no chunk).
fn band_parts(rows: usize, row_len: usize, n: usize) -> (usize, usize) {
    let n = n.max(1);
    let (base, extra) = (rows / n, rows % n);
    (extra * (base + 1) * row_len, base)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_rows_exactly_once() {
        for h in [0, 1, 7, 100, 479] {
            for n in 0..6 {
                let b = split_rows(h, n);
                assert_eq!(b.len(), n.max(1));
                assert_eq!(b.first().map(|r| r.start), Some(0));
                assert_eq!(b.last().map(|r| r.end), Some(h));
                for w in b.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                    assert!(w[0].len() >= w[1].len() && w[0].len() <= w[1].len() + 1);
                }
                assert!(row_band(h, n, n.max(1)).is_empty());
            }
        }
    }

    #[test]
    fn chunks_are_the_non_empty_bands() {
        for rows in [0usize, 1, 2, 5, 9, 10, 31] {
            for n in 0..12 {
                for row_len in [1usize, 3] {
                    let mut data: Vec<usize> = (0..rows * row_len).collect();
                    let want: Vec<Vec<usize>> = split_rows(rows, n)
                        .into_iter()
                        .filter(|r| !r.is_empty())
                        .map(|r| (r.start * row_len..r.end * row_len).collect())
                        .collect();
                    let got: Vec<Vec<usize>> = band_chunks_mut(&mut data, row_len, n)
                        .map(|c| c.to_vec())
                        .collect();
                    assert_eq!(got, want, "{rows} rows, {n} bands");
                }
            }
        }
    }
}
