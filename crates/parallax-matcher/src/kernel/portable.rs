//! Portable vector kernel: the scalar kernel's integers, computed with loops over fixed
//! groups of [`LANE_GROUP`] lanes and without data-dependent branches, which the compiler
//! turns into the target's baseline SIMD (NEON on aarch64, SSE2 on x86_64) with no
//! `unsafe` and no feature detection. It is the default where no `std::arch` kernel
//! exists (aarch64 robot computers: Raspberry Pi 5, Jetson) and is tested against
//! [`super::scalar`] bit for bit on every machine. The column update and row start are the
//! scalar kernel's own (already branch-free lane loops); what differs is the per-pixel part.

use super::scalar::{flush_right, start_row, update_column};
use super::scratch::{KernelScratch, RowPair};
use crate::geometry::{Geometry, LANE_GROUP, NONE};

pub(crate) fn match_row(g: &Geometry, rows: &RowPair<'_>, s: &mut KernelScratch) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let w = g.width;
    start_row(g, rows, s);
    for x in 0..w {
        let c = x as isize + rad;
        update_column(g, rows, c, &mut s.hsad);
        let add = &s.hsad[(c + rad) as usize * lanes..][..lanes];
        let sub = &s.hsad[x * lanes..][..lanes];
        for (((cost, sum), &a), &b) in s.costs.iter_mut().zip(&mut s.sums).zip(add).zip(sub) {
            let v = sum.wrapping_add(a);
            *cost = v;
            *sum = v.wrapping_sub(b);
        }
        // lanes outside [kmin, kmax] (pad lanes, right centre outside the image)
        let (kmin, kmax) = g.lane_range(x);
        let lo = kmin.clamp(0, lanes as i32) as usize;
        let hi = (kmax + 1).clamp(0, lanes as i32) as usize;
        s.costs[..lo].fill(NONE);
        s.costs[hi.max(lo)..].fill(NONE);
        let (kb, best) = first_minimum(&s.costs);
        store_winner(x, s, lanes, kb, best);
        if x >= g.right_columns() {
            continue;
        }
        // right-image winners: shift one lane down, then keep strict minima
        s.rmin.copy_within(1..=lanes, 0);
        s.ridx.copy_within(1..=lanes, 0);
        keep_minima(
            &mut s.rmin[..lanes],
            &mut s.ridx[..lanes],
            &s.costs,
            &s.tvals,
        );
        let j = g.right_of_lane0(x);
        if (0..w as isize).contains(&j) {
            s.row.right[j as usize] = s.ridx[0];
        }
    }
    flush_right(g, s);
}

/// Where `costs` is strictly below `min`, takes it and its index `t` (a mask blend, so
/// the loop vectorises).
#[inline]
fn keep_minima(min: &mut [u16], idx: &mut [u16], costs: &[u16], t: &[u16]) {
    let groups = min
        .chunks_exact_mut(LANE_GROUP)
        .zip(idx.chunks_exact_mut(LANE_GROUP))
        .zip(
            costs
                .chunks_exact(LANE_GROUP)
                .zip(t.chunks_exact(LANE_GROUP)),
        );
    for ((m, i), (c, t)) in groups {
        for k in 0..LANE_GROUP {
            let mask = u16::from(c[k] < m[k]).wrapping_neg();
            m[k] = (c[k] & mask) | (m[k] & !mask);
            i[k] = (t[k] & mask) | (i[k] & !mask);
        }
    }
}

/// [`super::scalar::store_winner`] with the runner-up as two slice minima (vectorised).
#[inline]
fn store_winner(x: usize, s: &mut KernelScratch, lanes: usize, kb: usize, best: u16) {
    let row = &mut s.row;
    if kb == usize::MAX {
        row.best[x] = NONE;
        row.cost[x] = NONE;
        row.cost_dm1[x] = NONE;
        row.cost_dp1[x] = NONE;
        row.second[x] = NONE;
        return;
    }
    let costs = &s.costs;
    row.best[x] = (lanes - 1 - kb) as u16;
    row.cost[x] = best;
    row.cost_dm1[x] = costs.get(kb + 1).copied().unwrap_or(NONE);
    row.cost_dp1[x] = if kb > 0 { costs[kb - 1] } else { NONE };
    // every lane k with |k - kb| > 1
    let below = costs[..kb.saturating_sub(1)].iter().copied().min();
    let above = costs.get(kb + 2..).and_then(|c| c.iter().copied().min());
    row.second[x] = below.into_iter().chain(above).min().unwrap_or(NONE);
}

/// The first lane holding the smallest cost and that cost (`usize::MAX` and NONE when
/// every lane is NONE), as the scalar kernel's strict `<` scan finds them: per lane
/// position of a group the first group reaching the minimum, then the smallest index.
#[inline]
fn first_minimum(costs: &[u16]) -> (usize, u16) {
    let mut min = [NONE; LANE_GROUP];
    let mut at = [u16::MAX; LANE_GROUP];
    for (g, group) in costs.chunks_exact(LANE_GROUP).enumerate() {
        let base = (g * LANE_GROUP) as u16;
        for (j, ((m, a), &c)) in min.iter_mut().zip(&mut at).zip(group).enumerate() {
            let better = c < *m;
            *m = if better { c } else { *m };
            *a = if better { base + j as u16 } else { *a };
        }
    }
    let best = min.iter().copied().min().unwrap_or(NONE);
    if best == NONE {
        return (usize::MAX, NONE);
    }
    let kb = min
        .iter()
        .zip(&at)
        .filter(|&(&m, _)| m == best)
        .map(|(_, &a)| a)
        .min()
        .unwrap_or(u16::MAX);
    (usize::from(kb), best)
}
