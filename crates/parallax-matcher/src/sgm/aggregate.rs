//! The path recurrence of semi-global matching, one image row at a time:
//!
//! `L_r(p, d) = C(p, d) + min(L_r(p−r, d), L_r(p−r, d±1) + P1, min_k L_r(p−r, k) + P2)
//!              − min_k L_r(p−r, k)`
//!
//! written once over [`Lanes`] and instantiated per instruction set. A path slot holds
//! `dp` lanes between two sentinels, so the `d ± 1` neighbours are plain unaligned loads;
//! a pixel with no predecessor on a path reads the all-zero slot (`L_r = C`).

use super::buffers::PathRow;
use super::lanes::Lanes;
use super::params::PATH_SENTINEL;

/// Everything a row pass reads and writes besides its path rows.
pub(crate) struct RowCtx<'a> {
    pub width: usize,
    pub dp: usize,
    pub p1: u8,
    /// P2 by the intensity step to a path's predecessor ([`super::params::SgmParams::p2_by_step`]).
    pub p2_by_step: &'a [u8; 256],
    /// Whether `p2_by_step` is one value (the image is then not read).
    pub p2_constant: bool,
    /// The left image's row and the pass's previous row (the first row of a pass: unused).
    pub image: &'a [u8],
    pub image_prev: &'a [u8],
    /// The row's matching costs, `width * dp`.
    pub cost: &'a [u8],
    /// The zero slot (`dp` zeros) read by pixels without a predecessor.
    pub zero: &'a [u8],
}

/// Updates `NP` paths of one pixel and writes `s_out = s_in + Σ paths` in u16 (`s_in`
/// may be `s_out` itself, or null for 0). Returns each path's new minimum.
///
/// The `d ± 1` neighbours are the slot's own lane groups shifted by one lane, the lane
/// beyond either end being [`PATH_SENTINEL`]: aligned loads only.
///
/// # Safety
/// `c` has `dp` lanes, `s_in`/`s_out` `dp` u16 lanes; each `prev[i]` has `dp` readable
/// lanes; each `out[i]` has `dp` writable lanes; `dp` is a multiple of `L::N`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn steps<L: Lanes, const NP: usize, const SETTLED: usize>(
    c: *const u8,
    prev: [*const u8; NP],
    pmin: [u8; NP],
    out: [*mut u8; NP],
    s_in: *const u16,
    s_out: *mut u16,
    dp: usize,
    (p1, p2): (u8, [u8; NP]),
) -> [u8; NP] {
    // plain loops, not array `map`: a closure call would not inherit the caller's
    // target features, and its intrinsics would stay out of line
    let vp1 = L::splat(p1);
    let mut pm = [vp1; NP];
    let mut pm2 = [vp1; NP];
    for i in 0..NP {
        pm[i] = L::splat(pmin[i]);
        // a vector add, not a second broadcast (saturating as `u8::saturating_add`)
        pm2[i] = L::adds(pm[i], L::splat(p2[i]));
    }
    let mut mins = [L::splat(u8::MAX); NP];
    let sentinel = L::splat(PATH_SENTINEL);
    let mut k = 0;
    while k < dp {
        // SAFETY: every pointer is valid for lanes 0..dp and k - N, k + N are only read
        // inside them (see the contract).
        unsafe {
            let cv = L::load(c.add(k));
            let mut acc = L::acc_load(if s_in.is_null() { s_in } else { s_in.add(k) });
            for i in 0..NP {
                let p = prev[i].add(k);
                let same = L::load(p);
                // the first SETTLED paths continue a previous row's slots
                let (lower, upper) = L::neighbours(p, k, dp, same, sentinel, i < SETTLED);
                let below = L::adds(lower, vp1);
                let above = L::adds(upper, vp1);
                let t = L::min(L::min(same, below), L::min(above, pm2[i]));
                // t >= pmin: every candidate is at least the predecessor's minimum
                let v = L::adds(cv, L::sub(t, pm[i]));
                L::store(out[i].add(k), v);
                mins[i] = L::min(mins[i], v);
                acc = L::acc_add(acc, v);
            }
            L::acc_store(s_out.add(k), acc);
        }
        k += L::N;
    }
    let mut out_mins = [0u8; NP];
    for i in 0..NP {
        out_mins[i] = L::hmin(mins[i]);
    }
    out_mins
}

/// How a row pass runs its horizontal paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Horizontal {
    /// Left→right fused with the vertical paths (x ascending), and right→left (x
    /// descending) in the same loop, each adding to the sum the other started: the
    /// five-path pass, and the eight-path top-down pass (two serial chains that overlap).
    BothDirections,
    /// None: the vertical paths only, the eight-path bottom-up pass (its horizontal paths
    /// ran top-down; with no serial chain the pixels of a row are independent work).
    Vertical,
}

/// One row of a pass: the three paths from the previous row of the pass (straight, from
/// the left, from the right) and the horizontal path(s) into `s_out = s_in + Σ paths`
/// (`width * dp`). `prev` is `None` on the pass's first row.
///
/// # Safety
/// Buffers sized by `PathRow::prepare(width, dp)`, `lr` four slots, `s_in`/`s_out`
/// `width * dp` lanes, `dp` a multiple of `L::N`; with [`Horizontal::BothDirections`] no
/// `s_in` (the two chains make the sum).
#[inline(always)]
pub(crate) unsafe fn row_pass<L: Lanes>(
    ctx: &RowCtx<'_>,
    prev: Option<[&PathRow; 3]>,
    cur: [&mut PathRow; 3],
    lr: &mut [u8],
    s_in: Option<&[u16]>,
    s_out: &mut [u16],
    horizontal: Horizontal,
) {
    let (w, dp) = (ctx.width, ctx.dp);
    let ps = dp;
    let p1 = ctx.p1;
    // P2 towards a predecessor of intensity `q` (a pixel with no predecessor reads the zero
    // slot, where P2 cannot win: any value serves)
    let p2_to = |x: usize, q: Option<u8>| match q {
        Some(q) if !ctx.p2_constant => ctx.p2_by_step[usize::from(ctx.image[x].abs_diff(q))],
        _ => ctx.p2_by_step[0],
    };
    let has_prev = prev.is_some();
    let above = |x: Option<usize>| x.filter(|_| has_prev).map(|x| ctx.image_prev[x]);
    let [cs, cl, cr] = cur;
    let mut lr_min = 0u8;
    let mut rl_min = 0u8;
    let both = horizontal == Horizontal::BothDirections;
    // both chains write the sum themselves: there is no earlier sum to add to
    debug_assert!(!both || s_in.is_none(), "BothDirections takes no s_in");
    let s_base = s_in.map_or(std::ptr::null(), <[u16]>::as_ptr);
    // raw row pointers, offset by x * dp in the loop (the contract sizes every row); the
    // loop's bookkeeping stays in a few registers
    let zero = ctx.zero.as_ptr();
    let cost = ctx.cost.as_ptr();
    let s_out_p = s_out.as_mut_ptr();
    let lr_p = lr.as_mut_ptr();
    let outs_p = [
        cs.lanes.as_mut_slice().as_mut_ptr(),
        cl.lanes.as_mut_slice().as_mut_ptr(),
        cr.lanes.as_mut_slice().as_mut_ptr(),
    ];
    let mins_p = [
        cs.mins.as_mut_ptr(),
        cl.mins.as_mut_ptr(),
        cr.mins.as_mut_ptr(),
    ];
    let prev_p = prev.map(|[a, b, c]| {
        (
            [a, b, c].map(|r| r.lanes.as_slice().as_ptr()),
            [a, b, c].map(|r| r.mins.as_ptr()),
        )
    });
    let p2_constant = [ctx.p2_by_step[0]; 4];
    for i in 0..w {
        // step i: the left→right (and vertical) pixel x = i, the right→left one w − 1 − i
        let x = i;
        let off = x * dp;
        // SAFETY (loop body): x < w, so every slot offset below is inside its row, and the
        // lr slots inside its four; the pointers are the contract's buffers.
        unsafe {
            let (straight, from_left, from_right) = match prev_p {
                Some((l, m)) => (
                    (l[0].add(off), *m[0].add(x)),
                    if x > 0 {
                        (l[1].add(off - dp), *m[1].add(x - 1))
                    } else {
                        (zero, 0)
                    },
                    if x + 1 < w {
                        (l[2].add(off + dp), *m[2].add(x + 1))
                    } else {
                        (zero, 0)
                    },
                ),
                None => ((zero, 0), (zero, 0), (zero, 0)),
            };
            let c = cost.add(off);
            let s_out_x = s_out_p.add(off);
            let s_in_x = if both {
                // the right→left chain reached x at step w − 1 − x: add to its sum after that
                if w - 1 - x < i {
                    s_out_x.cast_const()
                } else {
                    std::ptr::null()
                }
            } else if s_base.is_null() {
                s_base
            } else {
                s_base.add(off)
            };
            if !both {
                let p2 = if ctx.p2_constant {
                    [p2_constant[0]; 3]
                } else {
                    [
                        p2_to(x, above(Some(x))),
                        p2_to(x, above(x.checked_sub(1))),
                        p2_to(x, above((x + 1 < w).then_some(x + 1))),
                    ]
                };
                let m = steps::<L, 3, 3>(
                    c,
                    [straight.0, from_left.0, from_right.0],
                    [straight.1, from_left.1, from_right.1],
                    [outs_p[0].add(off), outs_p[1].add(off), outs_p[2].add(off)],
                    s_in_x,
                    s_out_x,
                    dp,
                    (p1, p2),
                );
                *mins_p[0].add(x) = m[0];
                *mins_p[1].add(x) = m[1];
                *mins_p[2].add(x) = m[2];
                continue;
            }
            // the horizontal predecessor is the pixel visited just before
            let (prev_h, h_pmin) = if i == 0 {
                (zero, 0)
            } else {
                (lr_p.add(((i - 1) & 1) * ps).cast_const(), lr_min)
            };
            let out_h = lr_p.add((i & 1) * ps);
            let p2 = if ctx.p2_constant {
                p2_constant
            } else {
                let x_h = x.checked_sub(1);
                [
                    p2_to(x, above(Some(x))),
                    p2_to(x, above(x.checked_sub(1))),
                    p2_to(x, above((x + 1 < w).then_some(x + 1))),
                    p2_to(x, x_h.map(|q| ctx.image[q])),
                ]
            };
            let m = steps::<L, 4, 3>(
                c,
                [straight.0, from_left.0, from_right.0, prev_h],
                [straight.1, from_left.1, from_right.1, h_pmin],
                [
                    outs_p[0].add(off),
                    outs_p[1].add(off),
                    outs_p[2].add(off),
                    out_h,
                ],
                s_in_x,
                s_out_x,
                dp,
                (p1, p2),
            );
            *mins_p[0].add(x) = m[0];
            *mins_p[1].add(x) = m[1];
            *mins_p[2].add(x) = m[2];
            lr_min = m[3];
            {
                // right → left from the other end, a second horizontal chain in the same
                // loop (each chain is serial; together they overlap): pixel xr = w − 1 − i
                let xr = w - 1 - i;
                let (prev_rl, rl_pmin) = if i == 0 {
                    (zero, 0)
                } else {
                    (lr_p.add((2 + ((i - 1) & 1)) * ps).cast_const(), rl_min)
                };
                let out_rl = lr_p.add((2 + (i & 1)) * ps);
                let s = s_out_p.add(xr * dp);
                // the left→right step reached xr at step xr (this one included): add to it
                let s_in_rl = if xr <= i {
                    s.cast_const()
                } else {
                    std::ptr::null()
                };
                let c = cost.add(xr * dp);
                let p2 = if ctx.p2_constant {
                    [p2_constant[0]]
                } else {
                    [p2_to(xr, (xr + 1 < w).then(|| ctx.image[xr + 1]))]
                };
                // `s` is read before it is written at each lane group
                let m =
                    steps::<L, 1, 0>(c, [prev_rl], [rl_pmin], [out_rl], s_in_rl, s, dp, (p1, p2));
                rl_min = m[0];
            }
        }
    }
}
