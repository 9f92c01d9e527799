//! Scalar kernel: the definition of every integer the SIMD kernels must reproduce.

use super::scratch::{KernelScratch, RowPair};
use crate::geometry::{Geometry, NONE};

pub(crate) fn add_row(g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    for c in -rad..g.width as isize + rad {
        let lv = l[g.left_index(c)];
        let rr = &r[g.right_base(c)..][..lanes];
        let col = &mut hsad[(c + rad) as usize * lanes..][..lanes];
        for (h, &rv) in col.iter_mut().zip(rr) {
            *h = h.wrapping_add(u16::from(lv.abs_diff(rv)));
        }
    }
}

/// Vertical update of column `c`: + new row, - old row.
#[inline]
pub(crate) fn update_column(g: &Geometry, rows: &RowPair<'_>, c: isize, hsad: &mut [u16]) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let li = g.left_index(c);
    let (ln, lo) = (rows.lnew[li], rows.lold[li]);
    let base = g.right_base(c);
    let rn = &rows.rnew[base..][..lanes];
    let ro = &rows.rold[base..][..lanes];
    let col = &mut hsad[(c + rad) as usize * lanes..][..lanes];
    for ((h, &n), &o) in col.iter_mut().zip(rn).zip(ro) {
        let add = u16::from(ln.abs_diff(n));
        let sub = u16::from(lo.abs_diff(o));
        *h = h.wrapping_add(add).wrapping_sub(sub);
    }
}

/// Starts a row: the columns left of x = 0 enter the box sums, the right-image winner
/// state is reset.
pub(crate) fn start_row(g: &Geometry, rows: &RowPair<'_>, s: &mut KernelScratch) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    s.sums.fill(0);
    for c in -rad..rad {
        update_column(g, rows, c, &mut s.hsad);
        let col = &s.hsad[(c + rad) as usize * lanes..][..lanes];
        for (sum, &h) in s.sums.iter_mut().zip(col) {
            *sum = sum.wrapping_add(h);
        }
    }
    s.rmin.fill(NONE);
    s.ridx.fill(NONE);
    s.row.right.fill(NONE);
}

pub(crate) fn match_row(g: &Geometry, rows: &RowPair<'_>, s: &mut KernelScratch) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let w = g.width;
    start_row(g, rows, s);
    for x in 0..w {
        let c = x as isize + rad;
        update_column(g, rows, c, &mut s.hsad);
        let (kmin, kmax) = g.lane_range(x);
        let add = &s.hsad[(c + rad) as usize * lanes..][..lanes];
        let sub = &s.hsad[x * lanes..][..lanes];
        for k in 0..lanes {
            let v = s.sums[k].wrapping_add(add[k]);
            let valid = (k as i32) >= kmin && (k as i32) <= kmax;
            s.costs[k] = if valid { v } else { NONE };
            s.sums[k] = v.wrapping_sub(sub[k]);
        }
        winner(x, s, lanes);
        if x >= g.right_columns() {
            continue;
        }
        // right-image winners: shift one lane down, then keep strict minima
        for k in 0..lanes {
            s.rmin[k] = s.rmin[k + 1];
            s.ridx[k] = s.ridx[k + 1];
        }
        for k in 0..lanes {
            if s.costs[k] < s.rmin[k] {
                s.rmin[k] = s.costs[k];
                s.ridx[k] = s.tvals[k];
            }
        }
        let j = g.right_of_lane0(x);
        if (0..w as isize).contains(&j) {
            s.row.right[j as usize] = s.ridx[0];
        }
    }
    flush_right(g, s);
}

/// Writes the right winners still in lanes 1.. after the last column.
pub(crate) fn flush_right(g: &Geometry, s: &mut KernelScratch) {
    let cols = g.right_columns();
    if cols == 0 {
        return;
    }
    let j0 = g.right_of_lane0(cols - 1);
    for k in 1..g.lanes {
        let j = j0 + k as isize;
        if (0..g.width as isize).contains(&j) {
            s.row.right[j as usize] = s.ridx[k];
        }
    }
}

/// Winner-take-all over `s.costs` (first lane on ties) and the runner-up.
fn winner(x: usize, s: &mut KernelScratch, lanes: usize) {
    let mut best = NONE;
    let mut kb = usize::MAX;
    for (k, &c) in s.costs.iter().enumerate() {
        if c < best {
            best = c;
            kb = k;
        }
    }
    store_winner(x, s, lanes, kb, best);
}

/// Stores the winner `kb` (usize::MAX = none) of `s.costs` and its neighbours.
pub(crate) fn store_winner(x: usize, s: &mut KernelScratch, lanes: usize, kb: usize, best: u16) {
    let row = &mut s.row;
    if kb == usize::MAX {
        row.best[x] = NONE;
        row.cost[x] = NONE;
        row.cost_dm1[x] = NONE;
        row.cost_dp1[x] = NONE;
        row.second[x] = NONE;
        return;
    }
    row.best[x] = (lanes - 1 - kb) as u16;
    row.cost[x] = best;
    row.cost_dm1[x] = if kb + 1 < lanes {
        s.costs[kb + 1]
    } else {
        NONE
    };
    row.cost_dp1[x] = if kb > 0 { s.costs[kb - 1] } else { NONE };
    row.second[x] = s
        .costs
        .iter()
        .enumerate()
        .filter(|&(k, _)| k.abs_diff(kb) > 1)
        .map(|(_, &c)| c)
        .min()
        .unwrap_or(NONE);
}
