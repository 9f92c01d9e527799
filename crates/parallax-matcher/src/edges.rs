//! Edge refinement: removes the foreground fattening of window matching.
//!
//! A SAD window that straddles a depth edge is decided by the stronger texture,
//! usually the foreground's, so the foreground disparity leaks up to a window
//! radius into the background. Two row-local tests undo most of this, both from
//! data the kernel already holds for the row (column SADs, texture sums):
//!
//! - **Depth edges** (two valid pixels at most [`RUN_GAP`] apart whose disparities
//!   differ by at least [`EDGE_JUMP_PX`]): the foreground columns next to the edge
//!   are split between the two disparities where the summed column SADs are
//!   smallest (the border correction of Hirschmüller, Innocent & Garibaldi,
//!   "Real-time correlation-based stereo vision with reduced border errors", IJCV
//!   2002). Columns move to the background only when the background explains them
//!   clearly better ([`SPLIT_MARGIN_PERCENT`]); they become invalid.
//! - **Run ends** in front of an invalid stretch (typically a textureless
//!   background the texture or uniqueness test rejected, where no depth edge is
//!   seen): walking inwards, columns whose own 3x3 texture is weak against the
//!   window's ([`TRIM_TEXTURE_PERCENT`]) were matched through texture elsewhere in
//!   their window and become invalid, up to the first one with texture of its own.
//!
//! Both only invalidate, never move, a disparity, and both read only the row
//! itself, so any split of the image into bands gives the same result. Steps
//! smaller than [`EDGE_JUMP_PX`] are left alone: their fattening error is that small.

use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};
use crate::geometry::Geometry;
use crate::simd::{Simd, StagePath};
use crate::texture::texture_value;

/// Disparity step (pixels) between neighbours that counts as a depth edge.
pub const EDGE_JUMP_PX: i32 = 4;
/// Invalid pixels between two valid ones that still make them neighbours; a longer
/// gap ends a run.
pub const RUN_GAP: usize = 3;
/// A run-end column is weak when its 3x3 texture per pixel is below this percentage
/// of its window's texture per pixel.
pub const TRIM_TEXTURE_PERCENT: u32 = 60;
/// The same where the left border cuts the search range (stricter there, as the
/// other border rules).
pub const BORDER_TRIM_TEXTURE_PERCENT: u32 = 100;
/// Foreground columns go to the background only when their summed background SAD
/// is at least this much (percent) lower than their foreground SAD.
pub const SPLIT_MARGIN_PERCENT: i64 = 50;

const JUMP_FIXED: i32 = EDGE_JUMP_PX * SUBPIXEL_SCALE;

/// Scratch: the row as it was before refinement.
#[derive(Default)]
pub(crate) struct EdgeScratch {
    orig: Vec<i16>,
}

impl EdgeScratch {
    pub fn bytes(&self) -> usize {
        2 * self.orig.capacity()
    }
}

/// What the kernel left for one row.
pub(crate) struct RowEvidence<'a> {
    /// Column SADs, column c (from -radius) at (c + radius) * lanes, lane k = lanes - 1 - t.
    pub hsad: &'a [u16],
    /// Window texture per pixel.
    pub tex: &'a [u16],
    /// Padded prefiltered left rows y - 1, y, y + 1 (clamped at the image edges).
    pub left: [&'a [u8]; 3],
    /// Prefilter cap (the zero of the prefiltered values).
    pub cap: u8,
}

/// Refines one row of 1/8-px fixed-point disparities in place.
pub(crate) fn refine_row(
    simd: Simd,
    g: &Geometry,
    ev: &RowEvidence<'_>,
    s: &mut EdgeScratch,
    out: &mut [i16],
) {
    let w = g.width.min(out.len());
    s.orig.clear();
    s.orig.extend_from_slice(&out[..w]);
    let d = &s.orig;
    let reach = g.radius.max(1);
    // `x` is in front of `other` (or nothing is across the gap): fattening only
    // grows a foreground.
    let in_front =
        |x: usize, other: Option<usize>| other.is_none_or(|o| step(d, o, x) >= JUMP_FIXED);
    // Run ends the image makes (its edges, or where the run's disparity would
    // need right pixels past the left edge) are not texture gaps: left alone.
    let x_end = w.saturating_sub(g.radius);
    let image_cut_start =
        |b: usize| b <= g.radius || g.right_window_touches_edge(b - 1, disparity_index(g, d[b]));
    let image_cut_end = |a: usize| a + 1 >= x_end;
    let scan = Scan::of(simd);
    let mut prev: Option<usize> = None;
    let mut b = scan.next_valid(d, 0);
    while b < w {
        // b follows an invalid pixel or an edge step: the only places with work
        match prev.filter(|&a| b - a - 1 < RUN_GAP) {
            Some(a) if step(d, a, b).abs() >= JUMP_FIXED => {
                split_at_edge(g, ev, d, a, b, reach, out);
            }
            Some(_) => {}
            None => {
                // b starts a run; the run before it (if any) ended at prev
                if in_front(b, prev) && !image_cut_start(b) {
                    trim_run_end(g, ev, d, b, reach, Direction::Right, out);
                }
                if let Some(a) = prev.filter(|&a| in_front(a, Some(b)) && !image_cut_end(a)) {
                    trim_run_end(g, ev, d, a, reach, Direction::Left, out);
                }
            }
        }
        // skip the smooth rest of the run, then the invalid stretch after it
        let end = scan.run_end(d, b + 1);
        prev = Some(end - 1);
        b = scan.next_valid(d, end);
    }
    if let Some(a) = prev.filter(|&a| !image_cut_end(a)) {
        trim_run_end(g, ev, d, a, reach, Direction::Left, out);
    }
}

/// The two row scans of [`refine_row`] (most of its time on long smooth runs), with
/// AVX2 16 pixels per step where the CPU has it.
#[derive(Clone, Copy)]
struct Scan {
    avx2: bool,
}

impl Scan {
    /// The scans of the matcher's choice ([`Simd::stage_path`]).
    fn of(simd: Simd) -> Self {
        Self {
            avx2: simd.stage_path() == StagePath::Avx2,
        }
    }

    /// The first valid pixel at or after `i` (`d.len()` if none).
    fn next_valid(self, d: &[i16], i: usize) -> usize {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is only set where the CPU has AVX2 (`detect`, or a test
            // that checked); the function reads only inside `d`.
            return unsafe { x86::next_valid(d, i) };
        }
        next_valid_scalar(d, i)
    }

    /// The first pixel at or after `i` (>= 1) that is invalid or an edge step from its
    /// left neighbour (`d.len()` if none): where the smooth run through `i - 1` ends.
    fn run_end(self, d: &[i16], i: usize) -> usize {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: as in `next_valid`; `i >= 1`, so `d[i - 1]` is inside `d`.
            return unsafe { x86::run_end(d, i) };
        }
        run_end_scalar(d, i)
    }
}

fn next_valid_scalar(d: &[i16], i: usize) -> usize {
    (i..d.len())
        .find(|&x| d[x] != INVALID_CODE)
        .unwrap_or(d.len().max(i))
}

fn run_end_scalar(d: &[i16], i: usize) -> usize {
    (i..d.len())
        .find(|&x| d[x] == INVALID_CODE || step(d, x - 1, x).abs() >= JUMP_FIXED)
        .unwrap_or(d.len().max(i))
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{next_valid_scalar, run_end_scalar, INVALID_CODE, JUMP_FIXED};

    /// [`super::next_valid_scalar`], 16 pixels per step.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn next_valid(d: &[i16], mut i: usize) -> usize {
        let inv = _mm256_set1_epi16(INVALID_CODE);
        while i + 16 <= d.len() {
            // SAFETY: pixels i..i + 16 are inside `d`.
            let v = unsafe { _mm256_loadu_si256(d.as_ptr().add(i).cast()) };
            // two mask bits per pixel; a clear pair is a valid pixel
            let invalid = _mm256_movemask_epi8(_mm256_cmpeq_epi16(v, inv)) as u32;
            if invalid != u32::MAX {
                return i + (!invalid).trailing_zeros() as usize / 2;
            }
            i += 16;
        }
        next_valid_scalar(d, i)
    }

    /// [`super::run_end_scalar`], 16 pixels per step. The step is a saturating i16
    /// difference: it saturates only where |step| > 32767, far past the edge jump, so
    /// the test against the jump is exact.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run_end(d: &[i16], mut i: usize) -> usize {
        let inv = _mm256_set1_epi16(INVALID_CODE);
        // |step| >= jump: step > jump - 1 or step < 1 - jump
        let below = _mm256_set1_epi16(JUMP_FIXED as i16 - 1);
        let above = _mm256_set1_epi16(1 - JUMP_FIXED as i16);
        while i >= 1 && i + 16 <= d.len() {
            // SAFETY: pixels i - 1..i + 16 are inside `d`.
            let (cur, left) = unsafe {
                (
                    _mm256_loadu_si256(d.as_ptr().add(i).cast()),
                    _mm256_loadu_si256(d.as_ptr().add(i - 1).cast()),
                )
            };
            let step = _mm256_subs_epi16(cur, left);
            let jump = _mm256_or_si256(
                _mm256_cmpgt_epi16(step, below),
                _mm256_cmpgt_epi16(above, step),
            );
            let stop = _mm256_or_si256(_mm256_cmpeq_epi16(cur, inv), jump);
            let bits = _mm256_movemask_epi8(stop) as u32;
            if bits != 0 {
                return i + bits.trailing_zeros() as usize / 2;
            }
            i += 16;
        }
        run_end_scalar(d, i)
    }
}

/// d[b] - d[a] in fixed point.
fn step(d: &[i16], a: usize, b: usize) -> i32 {
    i32::from(d[b]) - i32::from(d[a])
}

#[derive(Clone, Copy)]
enum Direction {
    Left,
    Right,
}

/// The columns from `start` walking `dir` that stay on `start`'s surface (valid,
/// less than an edge step away), at most `reach` of them.
fn run_columns(
    d: &[i16],
    start: usize,
    reach: usize,
    dir: Direction,
) -> impl Iterator<Item = usize> + '_ {
    (0..reach)
        .map(move |i| match dir {
            Direction::Right => Some(start + i).filter(|&c| c < d.len()),
            Direction::Left => start.checked_sub(i),
        })
        .take_while(move |c| {
            c.is_some_and(|c| d[c] != INVALID_CODE && step(d, start, c).abs() < JUMP_FIXED)
        })
        .flatten()
}

/// Run end at `start` (its outer side invalid): weak columns walking inwards
/// become invalid, up to the first column with texture of its own.
fn trim_run_end(
    g: &Geometry,
    ev: &RowEvidence<'_>,
    d: &[i16],
    start: usize,
    reach: usize,
    dir: Direction,
    out: &mut [i16],
) {
    let side = (2 * g.radius + 1) as u32;
    let border_end = g.border_end();
    for c in run_columns(d, start, reach, dir) {
        let percent = if c < border_end {
            BORDER_TRIM_TEXTURE_PERCENT
        } else {
            TRIM_TEXTURE_PERCENT
        };
        // 3x3 texture / 9 < percent/100 * window texture / side^2, in integers
        let own = own_texture_3x3(g, ev, c);
        if 100 * side * side * own >= 9 * percent * u32::from(ev.tex[c]) {
            break;
        }
        out[c] = INVALID_CODE;
    }
}

/// Sum of |prefiltered - cap| over the 3x3 neighbourhood of column c.
fn own_texture_3x3(g: &Geometry, ev: &RowEvidence<'_>, c: usize) -> u32 {
    let centre = g.left_index(c as isize);
    ev.left
        .iter()
        .flat_map(|row| &row[centre - 1..=centre + 1])
        .map(|&v| u32::from(texture_value(v, ev.cap)))
        .sum()
}

/// Depth edge between valid pixels a < b: the foreground's first columns next to
/// the edge move to the background where that lowers the summed column SADs (the
/// last minimum wins, ties included), provided the background is clearly better
/// on them; the moved columns become invalid.
fn split_at_edge(
    g: &Geometry,
    ev: &RowEvidence<'_>,
    d: &[i16],
    a: usize,
    b: usize,
    reach: usize,
    out: &mut [i16],
) {
    let (fg, bg, dir) = if d[b] > d[a] {
        (b, a, Direction::Right)
    } else {
        (a, b, Direction::Left)
    };
    let (t_fg, t_bg) = (disparity_index(g, d[fg]), disparity_index(g, d[bg]));
    let (mut sum_bg, mut sum_fg) = (0i64, 0i64);
    let mut best = (0i64, 0usize);
    for (i, c) in run_columns(d, fg, reach, dir).enumerate() {
        sum_bg += i64::from(column_sad(g, ev, c, t_bg));
        sum_fg += i64::from(column_sad(g, ev, c, t_fg));
        // E(i + 1) - E(0): the first i + 1 columns costed at the background
        let delta = sum_bg - sum_fg;
        if delta <= best.0 && sum_bg * (100 + SPLIT_MARGIN_PERCENT) <= sum_fg * 100 {
            best = (delta, i + 1);
        }
    }
    for c in run_columns(d, fg, best.1, dir) {
        out[c] = INVALID_CODE;
    }
}

/// Disparity index t (d = min + t) nearest a fixed-point disparity, clamped to the range.
fn disparity_index(g: &Geometry, fixed: i16) -> usize {
    let whole = (i32::from(fixed) + SUBPIXEL_SCALE / 2).div_euclid(SUBPIXEL_SCALE);
    (whole - g.min_disparity).clamp(0, g.range as i32 - 1) as usize
}

/// Column SAD of column c at disparity index t over the row's window.
fn column_sad(g: &Geometry, ev: &RowEvidence<'_>, c: usize, t: usize) -> u16 {
    ev.hsad[(c + g.radius) * g.lanes + (g.lanes - 1 - t)]
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 32;

    struct Row {
        g: Geometry,
        hsad: Vec<u16>,
        tex: Vec<u16>,
        left: Vec<u8>,
    }

    impl Row {
        /// Every column textured, every column SAD 50.
        fn new() -> Self {
            let g = Geometry::new(W, 2, 0, 16);
            let left = vec![31 + 20; g.stride()];
            Self {
                hsad: vec![50; g.columns() * g.lanes],
                tex: vec![20 * 25; W],
                left,
                g,
            }
        }

        fn set_sad(&mut self, c: usize, t: usize, v: u16) {
            let g = &self.g;
            self.hsad[(c + g.radius) * g.lanes + g.lanes - 1 - t] = v;
        }

        fn run(&self, d: &[i16]) -> Vec<i16> {
            let ev = RowEvidence {
                hsad: &self.hsad,
                tex: &self.tex,
                left: [&self.left, &self.left, &self.left],
                cap: 31,
            };
            // the matcher's best choice (AVX2 scans here) and the portable scans agree
            let outs: Vec<Vec<i16>> = [Simd::detect(), Simd::Scalar]
                .into_iter()
                .map(|simd| {
                    let mut out = d.to_vec();
                    refine_row(simd, &self.g, &ev, &mut EdgeScratch::default(), &mut out);
                    out
                })
                .collect();
            assert_eq!(outs[0], outs[1], "AVX2 and portable scans differ");
            outs[0].clone()
        }
    }

    /// Disparity `px` (whole pixels) on columns `cols`, invalid elsewhere.
    fn row(runs: &[(std::ops::Range<usize>, i16)]) -> Vec<i16> {
        let mut d = vec![INVALID_CODE; W];
        for (cols, px) in runs {
            d[cols.clone()].fill(px * SUBPIXEL_SCALE as i16);
        }
        d
    }

    #[test]
    fn edge_columns_the_background_explains_clearly_better_become_invalid() {
        let mut r = Row::new();
        // background 4 px on 2..12, foreground 12 px on 12..24; columns 12 and 13
        // match the background far better, the rest the foreground
        let d = row(&[(2..12, 4), (12..24, 12)]);
        for c in 12..24 {
            let bg_better = c < 14;
            r.set_sad(c, 4, if bg_better { 10 } else { 90 });
            r.set_sad(c, 12, if bg_better { 90 } else { 10 });
        }
        let out = r.run(&d);
        let mut want = d.clone();
        want[12..14].fill(INVALID_CODE);
        assert_eq!(out, want);

        // the same with the foreground on the left: its last columns go
        let d = row(&[(2..12, 12), (12..24, 4)]);
        let mut r = Row::new();
        for c in 2..12 {
            let bg_better = c >= 10;
            r.set_sad(c, 4, if bg_better { 10 } else { 90 });
            r.set_sad(c, 12, if bg_better { 90 } else { 10 });
        }
        let out = r.run(&d);
        let mut want = d.clone();
        want[10..12].fill(INVALID_CODE);
        assert_eq!(out, want);
    }

    #[test]
    fn edges_without_clear_evidence_and_small_steps_are_left_alone() {
        let mut r = Row::new();
        // background better by less than the margin
        for c in 12..24 {
            r.set_sad(c, 4, 80);
            r.set_sad(c, 12, 100);
        }
        let d = row(&[(2..12, 4), (12..24, 12)]);
        assert_eq!(r.run(&d), d);
        // a step below EDGE_JUMP_PX is not an edge, whatever the costs
        for c in 12..24 {
            r.set_sad(c, 4, 0);
            r.set_sad(c, 7, 0);
        }
        let d = row(&[(2..12, 4), (12..24, 7)]);
        assert_eq!(r.run(&d), d);
    }

    /// Random codes: invalid runs, smooth runs, steps just below and at the edge jump,
    /// and values at both ends of the i16 range.
    fn random_row(w: usize, seed: u64) -> Vec<i16> {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut v = 100i16;
        (0..w)
            .map(|_| {
                let r = next();
                v = match r % 16 {
                    0 | 1 => INVALID_CODE,
                    2 => i16::MAX,
                    3 => INVALID_CODE + 1,
                    4 => v.saturating_add(JUMP_FIXED as i16),
                    5 => v.saturating_sub(JUMP_FIXED as i16 - 1),
                    6 => v.saturating_add(JUMP_FIXED as i16 - 1),
                    7 => v.saturating_sub(JUMP_FIXED as i16),
                    8 => (r >> 20) as i16,
                    _ if v == INVALID_CODE => 40,
                    _ => v.saturating_add((r >> 32) as i16 % 5),
                };
                v
            })
            .collect()
    }

    /// The AVX2 scans give the scalar scans' positions on every start of random rows.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn vector_scans_equal_scalar_scans() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let (scalar, vector) = (Scan { avx2: false }, Scan { avx2: true });
        for w in 0..120usize {
            for seed in 0..6u64 {
                let mut d = random_row(w, seed * 1000 + w as u64);
                if seed == 5 {
                    // long smooth and long invalid stretches
                    let half = w / 2;
                    d[..half].fill(INVALID_CODE);
                    d[half..]
                        .iter_mut()
                        .enumerate()
                        .for_each(|(k, v)| *v = k as i16);
                }
                for i in 0..=w {
                    let at = format!(
                        "w {w} seed {seed} i {i} {:?}",
                        &d[i.saturating_sub(1)..w.min(i + 3)]
                    );
                    assert_eq!(scalar.next_valid(&d, i), vector.next_valid(&d, i), "{at}");
                    if i >= 1 {
                        assert_eq!(scalar.run_end(&d, i), vector.run_end(&d, i), "{at}");
                    }
                }
            }
        }
    }

    #[test]
    fn weak_columns_at_a_foreground_run_end_become_invalid() {
        let mut r = Row::new();
        let pad = r.g.pad;
        // columns 11..13 have no texture of their own (their 3x3 neighbourhoods:
        // columns 10..14 flat); the run 12..24 starts in front of nothing
        for c in 10..14 {
            r.left[pad + c] = 31;
        }
        let d = row(&[(12..24, 6)]);
        let mut want = d.clone();
        // 12 is weak (11..13 flat); 13's neighbourhood holds column 14 (textured):
        // 1/3 of the texture of a full window, below 60 %
        want[12..14].fill(INVALID_CODE);
        assert_eq!(r.run(&d), want);
        // across the gap lies a nearer surface (14 px): the run 12.. is behind it,
        // so its weak start is not fattening and stays
        let d = row(&[(2..8, 14), (12..24, 6)]);
        assert_eq!(r.run(&d), d);
        // a run that starts where its disparity leaves the image on the left
        // (11 - 12 < radius) was cut by the image, not by a texture gap
        let d = row(&[(12..24, 12)]);
        assert_eq!(r.run(&d), d);
    }
}
