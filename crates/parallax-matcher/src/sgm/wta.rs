//! Winner-take-all on the summed path costs of one row, with OpenCV StereoSGBM's
//! filters: uniqueness, parabola sub-pixel to 1/8 px, and the left-right check against
//! the right image's winners read along the cost volume's diagonals.

use super::cost::valid_lanes;
use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};

/// Settings of the per-row decision.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WtaParams {
    pub min_d: i32,
    pub range: usize,
    pub dp: usize,
    /// Percent; a pixel whose second best (beyond ±1 of the winner) costs at most
    /// `min · 100 / (100 − ratio)` is invalid.
    pub uniqueness_ratio: u32,
    /// Whole pixels; negative = off.
    pub lr_max_diff: i32,
    /// See `SgmParams::reject_cut_range`.
    pub reject_cut_range: bool,
}

/// One pixel's decision: the winning lane, its cost and whether it is unique (no lane
/// beyond ±1 of it costs at most `min · 100 / (100 − ratio)`).
pub(crate) struct Winner {
    pub best: usize,
    pub min: u16,
    pub unique: bool,
}

impl WtaParams {
    /// The uniqueness test of a winner `min` against the best cost beyond ±1 lane.
    /// `<=`: an exact tie (a flat patch) is rejected, not answered with the first lane.
    #[inline(always)]
    pub(crate) fn unique(&self, min: u16, second: u16) -> bool {
        let keep = 100u32.saturating_sub(self.uniqueness_ratio);
        u64::from(second) * u64::from(keep) > u64::from(min) * 100
    }

    /// The largest cost that makes a winner `min` ambiguous (`second <= this` fails
    /// [`WtaParams::unique`]), capped at `u16::MAX`.
    #[cfg(test)]
    pub(crate) fn ambiguous_at_most(&self, min: u16) -> u16 {
        let keep = 100u32.saturating_sub(self.uniqueness_ratio);
        if keep == 0 {
            // second * 0 > min * 100 never holds: every winner is ambiguous
            return u16::MAX;
        }
        (u32::from(min) * 100 / keep).min(u32::from(u16::MAX)) as u16
    }

    /// [`WtaParams::ambiguous_at_most`] with the division by a multiply: for n = min · 100
    /// < 2^23 and keep <= 100, (n · ⌈2^32 / keep⌉) >> 32 = ⌊n / keep⌋ (the error
    /// n / 2^32 stays below 1 / keep).
    #[inline(always)]
    pub(crate) fn ambiguous_threshold(&self) -> impl Fn(u16) -> u16 {
        let keep = u64::from(100u32.saturating_sub(self.uniqueness_ratio));
        let mul = if keep == 0 {
            0
        } else {
            (1u64 << 32).div_ceil(keep)
        };
        move |min: u16| {
            if keep == 0 {
                return u16::MAX;
            }
            ((u64::from(min) * 100 * mul) >> 32).min(u64::from(u16::MAX)) as u16
        }
    }
}

/// The winner of pixel x over lanes `0..range`, updating the right image's winners
/// from the lanes `lo..hi` whose right pixel is inside the image: `right_best[xr + dp]`
/// is the least `(cost << 16) | lane` key of right pixel xr.
#[inline(always)]
pub(crate) fn winner_scalar(
    p: &WtaParams,
    sx: &[u16],
    x: usize,
    (lo, hi): (usize, usize),
    right_best: &mut [u32],
) -> Winner {
    let all = &sx[..p.range];
    let min = all.iter().copied().fold(u16::MAX, u16::min);
    let best = all.iter().position(|&v| v == min).unwrap_or(0);
    let below = all[..best.saturating_sub(1)].iter().copied();
    let above = all.get(best + 2..).unwrap_or(&[]).iter().copied();
    let second = below.chain(above).fold(u16::MAX, u16::min);
    // ties go to the smaller lane, as a scan in increasing x then lane would give
    let xr0 = x as i64 - i64::from(p.min_d) + p.dp as i64;
    for (j, &v) in all.iter().enumerate().take(hi).skip(lo) {
        let r = &mut right_best[(xr0 - j as i64) as usize];
        *r = (*r).min((u32::from(v) << 16) | j as u32);
    }
    Winner {
        best,
        min,
        unique: p.unique(min, second),
    }
}

/// Decides one row: `s` is `width * dp` summed costs; writes 1/8-px codes to `out`.
/// `pixel` decides a pixel whose lanes are all valid (a vector kernel or
/// [`winner_scalar`]); `right_best` is scratch.
#[inline(always)]
pub(crate) fn decide_row_with(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    right_best: &mut Vec<u32>,
    pixel: impl Fn(&[u16], usize, &mut [u32]) -> Winner,
) {
    start_row(p, out.len(), right_best, 0);
    let w = out.len();
    decide_pixels(p, s, out, 0..w, right_best, pixel);
    finish_row(p, out, right_best);
}

/// Resets the right image's winners of a row of `width` pixels (`right_best`: `width + dp`
/// entries, then `extra` more for the caller).
#[inline(always)]
pub(crate) fn start_row(p: &WtaParams, width: usize, right_best: &mut Vec<u32>, extra: usize) {
    right_best.clear();
    right_best.resize(width + p.dp + extra, u32::MAX);
}

/// The left-right check of a decided row.
#[inline(always)]
pub(crate) fn finish_row(p: &WtaParams, out: &mut [i16], right_best: &[u32]) {
    if p.lr_max_diff >= 0 {
        lr_check(p, out, right_best);
    }
}

/// Pixels `xs` of a row (see [`decide_row_with`]).
#[inline(always)]
pub(crate) fn decide_pixels(
    p: &WtaParams,
    s: &[u16],
    out: &mut [i16],
    xs: std::ops::Range<usize>,
    right_best: &mut [u32],
    pixel: impl Fn(&[u16], usize, &mut [u32]) -> Winner,
) {
    let w = out.len();
    for x in xs {
        let (lo, hi) = valid_lanes(x as i64, w as i64, p.min_d, p.range);
        if lo == hi {
            out[x] = INVALID_CODE;
            continue;
        }
        let sx = &s[x * p.dp..(x + 1) * p.dp];
        let win = if lo == 0 && hi == p.range {
            pixel(sx, x, right_best)
        } else {
            winner_scalar(p, sx, x, (lo, hi), right_best)
        };
        out[x] = code_of(p, sx, &win, (lo, hi));
    }
}

/// The code of a pixel with winner `win` over its valid lanes `lo..hi`: rejected (cut
/// range, uniqueness) or the winner with its parabola sub-pixel step.
#[inline(always)]
pub(crate) fn code_of(p: &WtaParams, sx: &[u16], win: &Winner, (lo, hi): (usize, usize)) -> i16 {
    let scale = SUBPIXEL_SCALE;
    let &Winner { best, min, unique } = win;
    // a cut range whose winner is its last lane, or too short to test uniqueness
    // lanes past the image edge compared the edge pixel: a winner there, or at the
    // last lane inside, most likely matches outside the image
    let cut = p.reject_cut_range && ((hi < p.range && best + 1 >= hi) || (lo > 0 && best <= lo));
    if cut || !unique {
        return INVALID_CODE;
    }
    let mut code = best as i32 * scale;
    if best > 0 && best + 1 < p.range {
        let (a, b) = (i32::from(sx[best - 1]), i32::from(sx[best + 1]));
        let denom = (a + b - 2 * i32::from(min)).max(1);
        code += div_small((a - b) * scale + denom, 2 * denom);
    }
    (code + p.min_d * scale) as i16
}

/// `num / den` rounded towards zero (as `/`) for `|num / den| <= SUBPIXEL_SCALE / 2 + 1`,
/// by counting multiples: the parabola step's numerator `(a − b)·scale + denom` over
/// `2·denom` lies in [−scale/2, scale/2 + 1] because `|a − b| <= a + b − 2·min`; an
/// integer division on every pixel was a large share of the decision's time.
#[inline(always)]
fn div_small(num: i32, den: i32) -> i32 {
    let n = num.abs();
    let mut q = 0;
    for t in 1..=SUBPIXEL_SCALE / 2 + 1 {
        q += i32::from(n >= t * den);
    }
    debug_assert_eq!(if num < 0 { -q } else { q }, num / den);
    if num < 0 {
        -q
    } else {
        q
    }
}

/// OpenCV's disp12MaxDiff test: a pixel is invalid when neither the floor nor the ceiling
/// of its disparity leads to a right pixel whose own winner agrees within `lr_max_diff`.
fn lr_check(p: &WtaParams, out: &mut [i16], right_best: &[u32]) {
    let w = out.len() as i64;
    let right_d = |xr: i64| -> Option<i64> {
        let key = right_best[(xr + p.dp as i64) as usize];
        (key != u32::MAX).then(|| i64::from(key & 0xFFFF) + i64::from(p.min_d))
    };
    let scale = i64::from(SUBPIXEL_SCALE);
    for x in 0..w {
        let code = out[x as usize];
        if code == INVALID_CODE {
            continue;
        }
        let c = i64::from(code);
        let (d_floor, d_ceil) = (c.div_euclid(scale), (c + scale - 1).div_euclid(scale));
        // as OpenCV: a right pixel outside the image or without a winner does not reject
        let fails = |d: i64| {
            let xr = x - d;
            (0..w).contains(&xr)
                && right_d(xr).is_some_and(|dr| (dr - d).abs() > i64::from(p.lr_max_diff))
        };
        if fails(d_floor) && fails(d_ceil) {
            out[x as usize] = INVALID_CODE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_counted_division_is_the_integer_division_of_every_parabola_step() {
        for min in [0i32, 1, 7, 300, 1200] {
            for da in 0..200 {
                for db in 0..200 {
                    let (a, b) = (min + da, min + db);
                    let denom = (a + b - 2 * min).max(1);
                    let num = (a - b) * SUBPIXEL_SCALE + denom;
                    assert_eq!(
                        div_small(num, 2 * denom),
                        num / (2 * denom),
                        "{a} {b} {min}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_multiplied_threshold_is_the_divided_one_and_matches_uniqueness() {
        for ratio in [0, 1, 5, 10, 15, 33, 50, 90, 99] {
            let p = WtaParams {
                min_d: 0,
                range: 64,
                dp: 64,
                uniqueness_ratio: ratio,
                lr_max_diff: 1,
                reject_cut_range: true,
            };
            let t = p.ambiguous_threshold();
            for min in (0..=u16::MAX).step_by(7).chain([u16::MAX]) {
                let at_most = p.ambiguous_at_most(min);
                assert_eq!(t(min), at_most, "ratio {ratio} min {min}");
                for second in [
                    at_most.saturating_sub(1),
                    at_most,
                    at_most.saturating_add(1),
                ] {
                    assert_eq!(
                        p.unique(min, second),
                        second > at_most,
                        "{ratio} {min} {second}"
                    );
                }
            }
        }
    }
}
