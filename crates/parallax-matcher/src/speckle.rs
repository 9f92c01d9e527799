//! Speckle filter (OpenCV `filterSpeckles` semantics): 4-connected regions whose
//! neighbouring disparities differ by at most `max_diff` px, of at most `max_size`
//! pixels, become invalid.
//!
//! Regions are global, yet the filter runs per band of rows: each band removes the
//! small regions that do not reach an *open* edge (a row with another band beyond it),
//! then [`filter_speckles_seams`] settles the regions that reach the rows beside each
//! seam with size-bounded flood fills over the merged map. Connected components do not
//! depend on the order they are found in, so the result equals [`filter_speckles`] on
//! the whole frame bit for bit, for any split (threads, or hosts of the distributed engine).

use parallax_image::{Image, INVALID_DISPARITY};

use crate::codes::SUBPIXEL_SCALE;
use crate::simd::{Simd, StagePath};

/// Buffers of the speckle filter, kept between frames.
#[derive(Default)]
pub struct SpeckleScratch {
    visited: Vec<bool>,
    stack: Vec<u32>,
    region: Vec<u32>,
    /// Runs and their union-find (the matcher's band pass).
    runs: Runs,
    /// Seam pass: 0 unseen, 1 in the current fill, 2 part of a region that stays.
    state: Vec<u8>,
}

impl SpeckleScratch {
    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.visited.capacity()
            + self.state.capacity()
            + 4 * (self.stack.capacity() + self.region.capacity())
            + self.runs.bytes()
    }
}

/// Which edges of a band have another band beyond them: regions reaching an open edge
/// may continue there, so the band alone cannot decide them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct OpenEdges {
    pub top: bool,
    pub bottom: bool,
}

/// Seam-pass states.
const UNSEEN: u8 = 0;
const FILLING: u8 = 1;
const KEPT: u8 = 2;

/// Removes small regions of similar disparity (they become [`INVALID_DISPARITY`]).
/// Allocates its buffers; use [`filter_speckles_with`] to reuse them.
pub fn filter_speckles(disparity: &mut Image<f32>, max_size: usize, max_diff: f32) {
    filter_speckles_with(
        disparity,
        max_size,
        max_diff,
        &mut SpeckleScratch::default(),
    );
}

/// [`filter_speckles`] with caller-kept buffers.
pub fn filter_speckles_with(
    disparity: &mut Image<f32>,
    max_size: usize,
    max_diff: f32,
    scratch: &mut SpeckleScratch,
) {
    if max_size == 0 {
        return;
    }
    let (w, h) = (disparity.width(), disparity.height());
    let data = disparity.data_mut();
    let visited = &mut scratch.visited;
    visited.clear();
    visited.resize(w * h, false);
    for start in 0..w * h {
        if visited[start] || !data[start].is_finite() {
            continue;
        }
        scratch.stack.clear();
        scratch.region.clear();
        visited[start] = true;
        scratch.stack.push(start as u32);
        while let Some(p) = scratch.stack.pop() {
            scratch.region.push(p);
            let p = p as usize;
            let v = data[p];
            let (x, y) = (p % w, p / w);
            let mut visit = |q: usize| {
                if !visited[q] && data[q].is_finite() && (data[q] - v).abs() <= max_diff {
                    visited[q] = true;
                    scratch.stack.push(q as u32);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
        }
        if scratch.region.len() <= max_size {
            for &p in &scratch.region {
                data[p as usize] = INVALID_DISPARITY;
            }
        }
    }
}

/// Finishes the speckle filter of a map merged from bands that were each filtered on
/// their own ([`crate::DisparityMatcher::compute_rows_speckled`]): `seams` are the first
/// rows of the bands (seam `y` lies between rows `y - 1` and `y`; 0 and rows past the
/// end are ignored). Every region reaching a row beside a seam becomes invalid when the
/// whole region has at most `max_size` pixels. The result equals [`filter_speckles`]
/// on the map the bands would have formed unfiltered, bit for bit; the cost is a
/// bounded flood fill per seam pixel that starts a region not already settled.
pub fn filter_speckles_seams(
    disparity: &mut Image<f32>,
    max_size: usize,
    max_diff: f32,
    seams: &[usize],
    scratch: &mut SpeckleScratch,
) {
    let (w, h) = (disparity.width(), disparity.height());
    let rule = Similarity {
        valid: |v: f32| v.is_finite(),
        similar: |a: f32, b: f32| (a - b).abs() <= max_diff,
        invalid: INVALID_DISPARITY,
    };
    let seams = seams.iter().copied();
    let map = disparity.data_mut();
    resolve_seams(
        map,
        w,
        h,
        seams,
        OpenEdges::default(),
        max_size,
        &rule,
        scratch,
    );
}

/// Largest |a - b| of 1/8-px codes that joins a region: values are exact multiples
/// of 1/8 px, so |a - b| <= max_diff (px) is |a8 - b8| <= floor(8 max_diff).
pub(crate) fn fixed_threshold(max_diff_px: f32) -> i32 {
    let scale = f64::from(SUBPIXEL_SCALE);
    (f64::from(max_diff_px) * scale)
        .floor()
        .min(f64::from(1u32 << 20)) as i32
}

/// The matcher's band pass on 1/8-px codes (`width` x `rows`, invalid = `invalid`):
/// every region of at most `max_size` pixels that does not reach an open edge becomes
/// `invalid`. Regions are labelled as runs (maximal horizontal segments of joined
/// pixels) merged by a union-find wherever two runs of adjacent rows touch, so the
/// cost is one comparison or two per pixel and one union per pair of touching runs.
#[allow(clippy::too_many_arguments)]
pub(crate) fn filter_band_fixed(
    simd: Simd,
    band: &mut [i16],
    width: usize,
    rows: usize,
    invalid: i16,
    max_size: usize,
    thr: i32,
    open: OpenEdges,
    scratch: &mut SpeckleScratch,
) {
    if max_size == 0 || width == 0 || rows == 0 {
        return;
    }
    let band = &mut band[..width * rows];
    let similar = |a: i16, b: i16| (i32::from(a) - i32::from(b)).abs() <= thr;
    let Runs {
        runs,
        row_start,
        parent,
        size,
        valid,
        join,
    } = &mut scratch.runs;
    runs.clear();
    row_start.clear();
    parent.clear();
    size.clear();
    // runs of every row, and unions with the runs of the row above that they touch
    for (y, line) in band.chunks_exact(width).enumerate() {
        let first = runs.len();
        row_start.push(first as u32);
        row_masks(simd, line, invalid, thr, valid, join);
        let edge = (open.top && y == 0) || (open.bottom && y + 1 == rows);
        // runs start where a valid pixel does not join its left neighbour, and end
        // at the next pixel that does not join (invalid or the next run's start)
        let mut x = next_bit(valid, join, true, 0, width);
        while x < width {
            let end = next_bit(join, join, false, x + 1, width);
            let id = runs.len() as u32;
            runs.push((x as u32, end as u32));
            parent.push(id);
            size.push((end - x) as u32 | if edge { OPEN_FLAG } else { 0 });
            x = next_bit(valid, join, true, end, width);
        }
        if y == 0 {
            continue;
        }
        let up_line = &band[(y - 1) * width..y * width];
        let up_first = row_start[y - 1] as usize;
        let mut u = up_first;
        for r in first..runs.len() {
            let (x0, x1) = runs[r];
            // runs of the row above overlapping [x0, x1)
            while u < first && runs[u].1 <= x0 {
                u += 1;
            }
            let mut v = u;
            while v < first && runs[v].0 < x1 {
                let (a, b) = (runs[v].0.max(x0) as usize, runs[v].1.min(x1) as usize);
                let touch = line[a..b]
                    .iter()
                    .zip(&up_line[a..b])
                    .any(|(&p, &q)| similar(p, q));
                if touch {
                    union(parent, size, r as u32, v as u32);
                }
                if runs[v].1 > x1 {
                    break;
                }
                v += 1;
            }
            u = v;
        }
    }
    // a root is the smallest run of its region, so parent[r] <= r: in increasing r,
    // parent[parent[r]] is already a root
    for r in 0..parent.len() {
        parent[r] = parent[parent[r] as usize];
    }
    for (y, line) in band.chunks_exact_mut(width).enumerate() {
        let start = row_start[y] as usize;
        let end = row_start.get(y + 1).map_or(runs.len(), |&e| e as usize);
        for (r, &(x0, x1)) in runs.iter().enumerate().take(end).skip(start) {
            let s = size[parent[r] as usize];
            if s & OPEN_FLAG == 0 && s as usize <= max_size {
                line[x0 as usize..x1 as usize].fill(invalid);
            }
        }
    }
}

/// The band pass's runs: (x0, x1) per run in row order, each row's first run, and
/// the union-find over runs (parent; size in pixels saturating at [`SIZE_MASK`],
/// [`OPEN_FLAG`] when the region reaches an open edge).
/// Also the bit masks of one row: valid pixels, and pixels joined to their left
/// neighbour.
#[derive(Default)]
struct Runs {
    runs: Vec<(u32, u32)>,
    row_start: Vec<u32>,
    parent: Vec<u32>,
    size: Vec<u32>,
    valid: Vec<u64>,
    join: Vec<u64>,
}

impl Runs {
    fn bytes(&self) -> usize {
        8 * (self.runs.capacity() + self.valid.capacity() + self.join.capacity())
            + 4 * (self.row_start.capacity() + self.parent.capacity() + self.size.capacity())
    }
}

/// Bit x of `valid`: pixel x is valid; of `join`: it is valid, so is pixel x - 1, and
/// they are within `thr` (bit 0 never). Bits past the row are 0.
fn row_masks(
    simd: Simd,
    line: &[i16],
    invalid: i16,
    thr: i32,
    valid: &mut Vec<u64>,
    join: &mut Vec<u64>,
) {
    let avx2 = simd.stage_path() == StagePath::Avx2;
    // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2.
    unsafe { row_masks_with(line, invalid, thr, valid, join, avx2) };
}

/// [`row_masks`], with the AVX2 chunks only when `avx2`.
///
/// # Safety
/// With `avx2` true, the CPU must support AVX2.
unsafe fn row_masks_with(
    line: &[i16],
    invalid: i16,
    thr: i32,
    valid: &mut Vec<u64>,
    join: &mut Vec<u64>,
    avx2: bool,
) {
    let w = line.len();
    let words = w.div_ceil(64);
    for m in [&mut *valid, &mut *join] {
        m.clear();
        m.resize(words, 0);
    }
    let scalar = |x: usize, valid: &mut [u64], join: &mut [u64]| {
        let v = line[x];
        let ok = v != invalid;
        let joined = ok
            && x > 0
            && line[x - 1] != invalid
            && (i32::from(v) - i32::from(line[x - 1])).abs() <= thr;
        valid[x / 64] |= u64::from(ok) << (x % 64);
        join[x / 64] |= u64::from(joined) << (x % 64);
    };
    // chunks of 32 pixels after the first (which has no left neighbour for x = 0)
    let mut vector_end = 0;
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: the caller detected AVX2; `row_masks_avx2` reads pixels 31..w - 1 of
        // `line` and writes the words of the chunks it covers.
        vector_end = unsafe { row_masks_avx2(line, invalid, thr, valid, join) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = avx2;
    for x in (0..w.min(MASK_CHUNK)).chain(vector_end.max(MASK_CHUNK)..w) {
        scalar(x, valid, join);
    }
}

/// Pixels per vector step of [`row_masks_avx2`].
const MASK_CHUNK: usize = 32;

/// [`row_masks`] of the chunks [32 c, 32 c + 32) for c = 1, 2, ... that fit in the row;
/// returns where they end (0 if none).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_masks_avx2(
    line: &[i16],
    invalid: i16,
    thr: i32,
    valid: &mut [u64],
    join: &mut [u64],
) -> usize {
    use std::arch::x86_64::*;
    let w = line.len();
    let inv = _mm256_set1_epi16(invalid);
    let thr16 = _mm256_set1_epi16(thr.clamp(0, i32::from(u16::MAX)) as u16 as i16);
    let (none_similar, all_similar) = (thr < 0, thr >= i32::from(u16::MAX));
    let ones = _mm256_set1_epi16(-1);
    // 16 pixels at p and their left neighbours: (valid, joined) masks
    let masks = |p: *const i16| {
        // SAFETY: the caller passes a p with p - 1 .. p + 16 inside `line`.
        let (a, b) = unsafe {
            (
                _mm256_loadu_si256(p as *const __m256i),
                _mm256_loadu_si256(p.sub(1) as *const __m256i),
            )
        };
        let ok = _mm256_xor_si256(_mm256_cmpeq_epi16(a, inv), ones);
        let both = _mm256_andnot_si256(_mm256_cmpeq_epi16(b, inv), ok);
        // |a - b| as u16 (exact: max - min of i16 fits)
        let diff = _mm256_sub_epi16(_mm256_max_epi16(a, b), _mm256_min_epi16(a, b));
        let similar = if none_similar {
            _mm256_setzero_si256()
        } else if all_similar {
            ones
        } else {
            _mm256_cmpeq_epi16(_mm256_min_epu16(diff, thr16), diff)
        };
        (ok, _mm256_and_si256(both, similar))
    };
    // 32 lanes of 0 / -1 in pixel order -> 32 bits
    let bits = |lo: __m256i, hi: __m256i| {
        let packed = _mm256_permute4x64_epi64(_mm256_packs_epi16(lo, hi), 0b11_01_10_00);
        _mm256_movemask_epi8(packed) as u32 as u64
    };
    let mut x = MASK_CHUNK;
    while x + MASK_CHUNK <= w {
        // SAFETY: 1 <= x - 1 and x + 32 <= w.
        let p = unsafe { line.as_ptr().add(x) };
        let (v0, j0) = masks(p);
        // SAFETY: as above, 16 pixels further.
        let (v1, j1) = masks(unsafe { p.add(16) });
        let shift = x % 64;
        valid[x / 64] |= bits(v0, v1) << shift;
        join[x / 64] |= bits(j0, j1) << shift;
        x += MASK_CHUNK;
    }
    if x == MASK_CHUNK {
        0
    } else {
        x
    }
}

/// The first x in [from, width) whose bit is set in `a & !b` (`and_not`) or clear in
/// `a` (otherwise, with `b` = `a`); `width` if none.
#[inline]
fn next_bit(a: &[u64], b: &[u64], and_not: bool, from: usize, width: usize) -> usize {
    let mut i = from / 64;
    if i >= a.len() {
        return width;
    }
    let word = |i: usize| if and_not { a[i] & !b[i] } else { !a[i] };
    let mut m = word(i) & (u64::MAX << (from % 64));
    loop {
        if m != 0 {
            return (i * 64 + m.trailing_zeros() as usize).min(width);
        }
        i += 1;
        if i == a.len() {
            return width;
        }
        m = word(i);
    }
}

/// Set in a root's size when its region reaches an open edge.
const OPEN_FLAG: u32 = 1 << 31;
/// Sizes saturate here (a region this large stays for any `max_size` below it).
const SIZE_MASK: u32 = OPEN_FLAG - 1;

/// Root of run `i`, halving the path on the way.
#[inline]
fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let grand = parent[parent[i as usize] as usize];
        parent[i as usize] = grand;
        i = grand;
    }
    i
}

/// Joins the regions of runs `a` and `b` (the smaller root index becomes the root).
#[inline]
fn union(parent: &mut [u32], size: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra == rb {
        return;
    }
    let (root, child) = (ra.min(rb) as usize, ra.max(rb) as usize);
    parent[child] = root as u32;
    let (sr, sc) = (size[root], size[child]);
    let flag = (sr | sc) & OPEN_FLAG;
    let total = ((sr & SIZE_MASK) as u64 + (sc & SIZE_MASK) as u64).min(u64::from(SIZE_MASK));
    size[root] = total as u32 | flag;
}

/// [`filter_speckles_seams`] on 1/8-px codes of `width` x `rows`, whose own top and
/// bottom edges may be open (the rows are one host's band of a distributed frame).
#[allow(clippy::too_many_arguments)]
pub(crate) fn resolve_seams_fixed(
    codes: &mut [i16],
    width: usize,
    rows: usize,
    seams: impl Iterator<Item = usize>,
    open: OpenEdges,
    invalid: i16,
    max_size: usize,
    thr: i32,
    scratch: &mut SpeckleScratch,
) {
    let rule = Similarity {
        valid: |v: i16| v != invalid,
        similar: |a: i16, b: i16| (i32::from(a) - i32::from(b)).abs() <= thr,
        invalid,
    };
    resolve_seams(codes, width, rows, seams, open, max_size, &rule, scratch);
}

/// When two neighbouring values join a region, and the value that removes a pixel.
struct Similarity<T, V, S> {
    valid: V,
    similar: S,
    invalid: T,
}

#[allow(clippy::too_many_arguments)]
fn resolve_seams<T: Copy, V: Fn(T) -> bool, S: Fn(T, T) -> bool>(
    data: &mut [T],
    w: usize,
    h: usize,
    seams: impl Iterator<Item = usize>,
    open: OpenEdges,
    max_size: usize,
    rule: &Similarity<T, V, S>,
    scratch: &mut SpeckleScratch,
) {
    let mut seams = seams.filter(|&y| y > 0 && y < h).peekable();
    if max_size == 0 || w == 0 || seams.peek().is_none() {
        return;
    }
    let SpeckleScratch {
        state,
        stack,
        region,
        ..
    } = scratch;
    state.clear();
    state.resize(w * h, UNSEEN);
    for seam in seams {
        for start in (seam - 1) * w..(seam + 1) * w {
            if state[start] != UNSEEN || !(rule.valid)(data[start]) {
                continue;
            }
            let fill = BoundedFill {
                w,
                h,
                open,
                max_size,
            };
            if fill.stays(data, start, rule, state, stack, region) {
                for &p in region.iter() {
                    state[p as usize] = KEPT;
                }
            } else {
                for &p in region.iter() {
                    data[p as usize] = rule.invalid;
                }
            }
        }
    }
}

/// A flood fill that stops as soon as its region is known to stay.
struct BoundedFill {
    w: usize,
    h: usize,
    open: OpenEdges,
    max_size: usize,
}

impl BoundedFill {
    /// Whether the region of `start` stays: it has more than `max_size` pixels, joins a
    /// region already kept, or reaches an open edge. `region` holds every pixel reached.
    fn stays<T: Copy, V: Fn(T) -> bool, S: Fn(T, T) -> bool>(
        &self,
        data: &[T],
        start: usize,
        rule: &Similarity<T, V, S>,
        state: &mut [u8],
        stack: &mut Vec<u32>,
        region: &mut Vec<u32>,
    ) -> bool {
        let (w, last_row) = (self.w, (self.h - 1) * self.w);
        stack.clear();
        region.clear();
        state[start] = FILLING;
        stack.push(start as u32);
        region.push(start as u32);
        while let Some(p) = stack.pop() {
            let p = p as usize;
            if (self.open.top && p < w) || (self.open.bottom && p >= last_row) {
                return true;
            }
            let v = data[p];
            let x = p % w;
            let neighbours = [
                (x > 0).then(|| p - 1),
                (x + 1 < w).then(|| p + 1),
                (p >= w).then(|| p - w),
                (p < last_row).then(|| p + w),
            ];
            for q in neighbours.into_iter().flatten() {
                let d = data[q];
                if !(rule.valid)(d) || !(rule.similar)(d, v) {
                    continue;
                }
                match state[q] {
                    UNSEEN => {
                        state[q] = FILLING;
                        stack.push(q as u32);
                        region.push(q as u32);
                        if region.len() > self.max_size {
                            return true;
                        }
                    }
                    KEPT => return true,
                    _ => {}
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codes::{code_to_px, INVALID_CODE as INV};

    /// Random 1/8-px codes: `spread` small gives large regions, every fifth pixel invalid.
    fn random_codes(w: usize, h: usize, spread: u64, seed: u64) -> Vec<i16> {
        let mut s = seed | 1;
        (0..w * h)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                if s.is_multiple_of(5) {
                    INV
                } else {
                    (s / 5 % spread) as i16 - 8
                }
            })
            .collect()
    }

    fn to_float(codes: &[i16], w: usize, h: usize) -> Image<f32> {
        Image::from_fn(w, h, |x, y| code_to_px(codes[y * w + x]))
    }

    fn same(a: &Image<f32>, b: &Image<f32>) -> bool {
        a.data()
            .iter()
            .zip(b.data())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    const CASES: usize = 60;
    fn case_params(case: usize) -> (u64, usize, f32) {
        (
            [3u64, 12, 40, 200][case % 4],
            [0usize, 1, 4, 30, 200][case % 5],
            [0.0f32, 0.125, 0.3, 1.0, 2.0][case % 5 * 7 % 5],
        )
    }

    /// The fixed-point band pass of a whole frame equals the f32 filter, also on rows
    /// long enough for the vector masks (whole and partial 32-pixel chunks) and with
    /// thresholds that join everything or nothing.
    #[test]
    fn fixed_path_equals_float_filter() {
        for (w, h, extra) in [
            (37usize, 23usize, 0usize),
            (64, 5, 1),
            (203, 17, 2),
            (97, 31, 3),
        ] {
            fixed_path_equals_float_filter_at(w, h, extra);
        }
    }

    fn fixed_path_equals_float_filter_at(w: usize, h: usize, extra: usize) {
        for case in 0..CASES {
            let (spread, size, diff) = case_params(case);
            let diff = match (extra, case % 7) {
                (0, _) => diff,
                (_, 0) => -1.0,
                (_, 1) => 1e9,
                _ => diff,
            };
            let seed = 0x1234_5678 + case as u64 + 1000 * extra as u64;
            let codes = random_codes(w, h, spread, seed);
            let mut float = to_float(&codes, w, h);
            filter_speckles(&mut float, size, diff);
            let mut scratch = SpeckleScratch::default();
            let thr = fixed_threshold(diff);
            let closed = OpenEdges::default();
            for simd in [Simd::detect(), Simd::Scalar] {
                let mut c = codes.clone();
                filter_band_fixed(simd, &mut c, w, h, INV, size, thr, closed, &mut scratch);
                assert!(same(&to_float(&c, w, h), &float), "case {case} {simd:?}");
            }
        }
    }

    /// Bands filtered on their own with open edges, then the seams settled, equal the
    /// whole-frame filter, for the fixed-point and the f32 seam pass, and with bands
    /// nested in bands (a host's rows split across its threads).
    #[test]
    fn bands_and_seams_equal_the_whole_frame() {
        let (w, h) = (29usize, 31usize);
        for case in 0..CASES {
            let (spread, size, diff) = case_params(case);
            let codes = random_codes(w, h, spread, 0x9abc_def1 + 7 * case as u64);
            let mut truth = to_float(&codes, w, h);
            filter_speckles(&mut truth, size, diff);
            let thr = fixed_threshold(diff);
            let mut scratch = SpeckleScratch::default();
            // hosts split the frame at `outer`, each host's rows split again at `inner`
            let outer = [0, 1 + case % 9, 12 + case % 5, h - 1 - case % 3, h];
            let mut banded = codes.clone();
            for host in outer.windows(2) {
                let (a, b) = (host[0], host[1]);
                let inner = [a, (a + b) / 2, ((a + b) / 2 + 1).min(b), b];
                for t in inner.windows(2) {
                    let (y0, y1) = (t[0], t[1]);
                    let open = OpenEdges {
                        top: y0 > 0,
                        bottom: y1 < h,
                    };
                    let rows = &mut banded[y0 * w..y1 * w];
                    let simd = [Simd::detect(), Simd::Scalar][case % 2];
                    let n = y1 - y0;
                    filter_band_fixed(simd, rows, w, n, INV, size, thr, open, &mut scratch);
                }
                let open = OpenEdges {
                    top: a > 0,
                    bottom: b < h,
                };
                let seams = inner.iter().map(|&y| y - a);
                let rows = &mut banded[a * w..b * w];
                let n = b - a;
                resolve_seams_fixed(rows, w, n, seams, open, INV, size, thr, &mut scratch);
            }
            let mut fixed = banded.clone();
            let closed = OpenEdges::default();
            let seams = outer.iter().copied();
            resolve_seams_fixed(
                &mut fixed,
                w,
                h,
                seams,
                closed,
                INV,
                size,
                thr,
                &mut scratch,
            );
            assert!(same(&to_float(&fixed, w, h), &truth), "fixed, case {case}");
            let mut float = to_float(&banded, w, h);
            filter_speckles_seams(&mut float, size, diff, &outer, &mut scratch);
            assert!(same(&float, &truth), "f32, case {case}");
        }
    }

    /// The AVX2 row masks equal the scalar ones (every row length up to a few chunks,
    /// thresholds that join nothing, some, or everything).
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn vector_row_masks_equal_scalar_row_masks() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let (mut v0, mut j0, mut v1, mut j1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        // neighbours at opposite ends of the i16 range: |a - b| near 65535 must not
        // wrap to a small difference
        let extremes: Vec<i16> = (0..150)
            .map(|x| [i16::MAX, i16::MIN + 1, i16::MAX - 3, -7, 0][x % 5])
            .collect();
        for w in 1..200usize {
            let line = if w % 7 == 0 {
                extremes[..w.min(extremes.len())].to_vec()
            } else {
                random_codes(w, 1, [3u64, 40, 70000][w % 3], 77 + w as u64)
            };
            for thr in [-1, 0, 5, 40, 70000] {
                // SAFETY: this test returns early on a CPU without AVX2.
                unsafe {
                    row_masks_with(&line, INV, thr, &mut v0, &mut j0, false);
                    row_masks_with(&line, INV, thr, &mut v1, &mut j1, true);
                }
                assert_eq!((&v0, &j0), (&v1, &j1), "w {w} thr {thr}");
            }
        }
    }

    #[test]
    fn small_island_is_removed_and_large_plane_kept() {
        let mut d = Image::from_fn(20, 10, |x, y| {
            if (3..5).contains(&x) && (3..5).contains(&y) {
                40.0
            } else {
                10.0 + 0.1 * x as f32
            }
        });
        filter_speckles(&mut d, 4, 1.0);
        assert!(!d.get(3, 3).is_finite() && !d.get(4, 4).is_finite());
        assert_eq!(d.get(10, 5), 11.0);
        // a region of 5 pixels survives max_size 4
        let mut e = Image::from_fn(20, 10, |x, y| if y == 0 && x < 5 { 40.0 } else { 10.0 });
        filter_speckles(&mut e, 4, 1.0);
        assert_eq!(e.get(2, 0), 40.0);
    }

    /// A 3-pixel island cut by a seam is removed by the seam pass, not by either band.
    #[test]
    fn island_across_a_seam_is_removed_by_the_seam_pass() {
        let mut d = Image::from_fn(8, 6, |x, y| {
            if x == 4 && (2..5).contains(&y) {
                30.0
            } else {
                5.0
            }
        });
        let before = d.clone();
        let mut scratch = SpeckleScratch::default();
        filter_speckles_seams(&mut d, 3, 1.0, &[3], &mut scratch);
        assert!(!d.get(4, 3).is_finite() && !d.get(4, 2).is_finite());
        assert!(!d.get(4, 4).is_finite());
        assert_eq!(d.get(0, 0), before.get(0, 0));
        // with max_size 2 it stays
        let mut e = before;
        filter_speckles_seams(&mut e, 2, 1.0, &[3], &mut scratch);
        assert_eq!(e.get(4, 3), 30.0);
    }

    #[test]
    fn invalid_pixels_separate_regions() {
        let mut d = Image::from_fn(9, 1, |x, _| if x == 4 { f32::INFINITY } else { 5.0 });
        filter_speckles(&mut d, 4, 1.0);
        assert!(d.data().iter().all(|v| !v.is_finite()));
    }
}
