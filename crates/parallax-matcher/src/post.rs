//! Per-row post-processing shared by every kernel: texture, uniqueness and
//! left-right filters, sub-pixel interpolation to 1/8 px (i16 fixed point).

use crate::kernel::{Geometry, RowCosts, NONE};
use crate::params::{LrCheck, MatcherParams, Subpixel};

/// Fixed-point scale of the i16 output: 1/8 pixel, as SVS.
pub const SUBPIXEL_SCALE: i32 = 8;
/// Value of an invalid pixel in the i16 fixed-point output.
pub const FIXED_INVALID: i16 = i16::MIN;
/// Percent base of the uniqueness ratio.
const PERCENT: u32 = 100;

/// Filter settings resolved once per frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PostParams {
    pub texture_threshold: u32,
    pub uniqueness_ratio: u32,
    pub lr_max_diff: i32,
    /// The right image's own winner must agree everywhere (not only at the border).
    pub full_lr: bool,
    pub subpixel: Subpixel,
}

impl PostParams {
    pub fn from_params(p: &MatcherParams) -> Self {
        Self {
            texture_threshold: p.texture_threshold,
            uniqueness_ratio: p.uniqueness_ratio,
            lr_max_diff: p.lr_max_diff,
            full_lr: p.lr_max_diff >= 0 && p.lr_check == LrCheck::Full,
            subpixel: p.subpixel,
        }
    }
}

/// Sub-pixel offset in 1/8 px of the minimum `c0` given its neighbours at d - 1
/// (`cm`) and d + 1 (`cp`); rounded half away from zero, clamped to +-1/2 px.
pub fn subpixel_offset_eighths(kind: Subpixel, cm: u16, c0: u16, cp: u16) -> i32 {
    if cm == NONE || cp == NONE {
        return 0;
    }
    let (cm, c0, cp) = (i32::from(cm), i32::from(c0), i32::from(cp));
    let den = match kind {
        Subpixel::Parabola => 2 * (cm + cp - 2 * c0),
        Subpixel::Equiangular => 2 * (cm.max(cp) - c0),
    };
    if den <= 0 {
        return 0;
    }
    let num = SUBPIXEL_SCALE * (cm - cp);
    // Integer quotient truncated towards zero. Computed in f64, which is exact here:
    // both operands are below 2^22, so the correctly rounded quotient truncates to
    // the same integer (and f64 division is much cheaper than idiv).
    let rounded = (f64::from(2 * num + num.signum() * den) / f64::from(2 * den)) as i32;
    let half = SUBPIXEL_SCALE / 2;
    rounded.clamp(-half, half)
}

/// Scratch of the left-right check of one row.
#[derive(Default)]
pub(crate) struct LrScratch {
    /// Best left cost that claimed each right pixel, and its disparity index.
    cost: Vec<u16>,
    index: Vec<u16>,
}

impl LrScratch {
    pub fn prepare(&mut self, width: usize) {
        self.cost.clear();
        self.cost.resize(width, NONE);
        self.index.clear();
        self.index.resize(width, NONE);
    }

    pub fn bytes(&self) -> usize {
        2 * (self.cost.capacity() + self.index.capacity())
    }
}

/// Turns one row of kernel results into 1/8-px fixed-point disparities.
///
/// Left-right check (OpenCV `disp12MaxDiff` semantics): every left pixel that passed
/// the texture and uniqueness tests claims its right pixel x - d; the cheapest claim
/// wins. A pixel fails when neither floor(d) nor ceil(d) of its sub-pixel disparity
/// points at a right pixel whose winning claim lies within `lr_max_diff` of it.
/// With the full check (SVS, [`LrCheck::Full`]) a pixel must first agree with the
/// right image's own winner at x - d; rejected pixels do not claim.
pub(crate) fn finish_row(
    g: &Geometry,
    p: &PostParams,
    row: &RowCosts,
    texture: &[u16],
    lr: &mut LrScratch,
    out: &mut [i16],
) {
    let w = g.width;
    let check_lr = p.lr_max_diff >= 0;
    if check_lr {
        lr.cost.fill(NONE);
        lr.index.fill(NONE);
    }
    // Columns whose window runs past the left or right image edge compare
    // replicated pixels: they are left invalid.
    let x_end = w.saturating_sub(g.radius);
    for (x, o) in out.iter_mut().enumerate().take(w) {
        if x >= x_end || x < g.radius {
            *o = FIXED_INVALID;
            continue;
        }
        *o = match pixel(p, row, texture, x) {
            // Where the image edge truncates the search, a minimum whose right window
            // touches the edge (within `radius` of the largest searchable disparity)
            // may continue beyond it; the runner-up must be clearly worse and the
            // right image's own winner must agree (the full left-right check).
            Some(t)
                if truncated(g, x)
                    && (i64::from(t) + g.radius as i64 >= t_max(g, x)
                        || !right_agrees(g, p, row, x, t)
                        || !unique(row, x, BORDER_UNIQUENESS_FACTOR * p.uniqueness_ratio)) =>
            {
                FIXED_INVALID
            }
            Some(t) if p.full_lr && !right_agrees(g, p, row, x, t) => FIXED_INVALID,
            Some(t) => {
                if check_lr {
                    let j = x as i64 - i64::from(g.min_disparity) - i64::from(t);
                    if let Ok(j) = usize::try_from(j) {
                        if j < w && row.cost[x] < lr.cost[j] {
                            lr.cost[j] = row.cost[x];
                            lr.index[j] = t;
                        }
                    }
                }
                let off = subpixel_offset_eighths(
                    p.subpixel,
                    row.cost_dm1[x],
                    row.cost[x],
                    row.cost_dp1[x],
                );
                ((g.min_disparity + i32::from(t)) * SUBPIXEL_SCALE + off) as i16
            }
            None => FIXED_INVALID,
        };
    }
    if !check_lr {
        return;
    }
    for (x, o) in out.iter_mut().enumerate().take(w) {
        if *o == FIXED_INVALID {
            continue;
        }
        let d8 = i32::from(*o);
        let lo = d8.div_euclid(SUBPIXEL_SCALE);
        let hi = (d8 + SUBPIXEL_SCALE - 1).div_euclid(SUBPIXEL_SCALE);
        let fails = |d: i32| {
            let j = x as i64 - i64::from(d);
            match usize::try_from(j).ok().and_then(|j| lr.index.get(j)) {
                Some(&tr) if tr != NONE => {
                    (i32::from(tr) + g.min_disparity - d).abs() > p.lr_max_diff
                }
                _ => false,
            }
        };
        if fails(lo) && fails(hi) {
            *o = FIXED_INVALID;
        }
    }
}

/// True when the image edge cuts the search range at column x.
fn truncated(g: &Geometry, x: usize) -> bool {
    t_max(g, x) < g.range as i64 - 1
}

/// The right image's winner at x - d is within `lr_max_diff` of t (always true when off).
fn right_agrees(g: &Geometry, p: &PostParams, row: &RowCosts, x: usize, t: u16) -> bool {
    if p.lr_max_diff < 0 {
        return true;
    }
    let j = x as i64 - i64::from(g.min_disparity) - i64::from(t);
    match usize::try_from(j).ok().and_then(|j| row.right.get(j)) {
        Some(&tr) if tr != NONE => (i32::from(tr) - i32::from(t)).abs() <= p.lr_max_diff,
        _ => true,
    }
}

/// Largest disparity index searchable at column x (the right centre x - d >= 0).
fn t_max(g: &Geometry, x: usize) -> i64 {
    (g.range as i64 - 1).min(x as i64 - i64::from(g.min_disparity))
}

/// Where the search is truncated, the uniqueness margin is this many times larger.
const BORDER_UNIQUENESS_FACTOR: u32 = 2;

/// The runner-up costs more than (1 + ratio/100) times the winner.
fn unique(row: &RowCosts, x: usize, ratio: u32) -> bool {
    let c0 = u32::from(row.cost[x]);
    let second = u32::from(row.second[x]);
    second > c0 && second > c0 + c0 * ratio / PERCENT
}

/// Texture and uniqueness tests; the winner's disparity index when it passes.
fn pixel(p: &PostParams, row: &RowCosts, texture: &[u16], x: usize) -> Option<u16> {
    let t = row.best[x];
    if t == NONE {
        return None;
    }
    if p.texture_threshold > 0 && u32::from(texture[x]) < p.texture_threshold {
        return None;
    }
    let c0 = u32::from(row.cost[x]);
    let second = u32::from(row.second[x]);
    // A distant disparity as good as the winner is always ambiguous.
    if second <= c0 || second <= c0 + c0 * p.uniqueness_ratio / PERCENT {
        return None;
    }
    Some(t)
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_neighbours_give_zero_offset() {
        for k in [Subpixel::Parabola, Subpixel::Equiangular] {
            assert_eq!(subpixel_offset_eighths(k, 50, 10, 50), 0);
        }
    }

    #[test]
    fn v_shaped_cost_is_recovered_exactly_by_equiangular() {
        // cost = 40 |d - 0.25|: cm = 50, c0 = 10, cp = 30 -> +0.25 px = +2/8
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, 50, 10, 30),
            2
        );
        // the parabola is pulled towards the integer: (50-30)/(2*(50+30-20)) = 1/6 px
        assert_eq!(subpixel_offset_eighths(Subpixel::Parabola, 50, 10, 30), 1);
        // mirrored
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, 30, 10, 50),
            -2
        );
    }

    #[test]
    fn float_quotient_equals_integer_quotient() {
        for cm in (0..3000u16).step_by(37) {
            for cp in (0..3000u16).step_by(41) {
                let c0 = cm.min(cp) / 2;
                for k in [Subpixel::Parabola, Subpixel::Equiangular] {
                    let (a, b, c) = (i32::from(cm), i32::from(c0), i32::from(cp));
                    let den = match k {
                        Subpixel::Parabola => 2 * (a + c - 2 * b),
                        Subpixel::Equiangular => 2 * (a.max(c) - b),
                    };
                    let num = 8 * (a - c);
                    let want = if den <= 0 {
                        0
                    } else {
                        ((2 * num + num.signum() * den) / (2 * den)).clamp(-4, 4)
                    };
                    assert_eq!(subpixel_offset_eighths(k, cm, c0, cp), want);
                }
            }
        }
    }

    #[test]
    fn missing_neighbour_gives_no_offset() {
        assert_eq!(
            subpixel_offset_eighths(Subpixel::Equiangular, NONE, 10, 30),
            0
        );
    }
}
