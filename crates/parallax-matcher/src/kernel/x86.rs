//! AVX2 and SSE4.1 kernels. Each is a line-by-line vector form of
//! [`super::scalar`]: same buffers, same order, same tie-breaking.
//!
//! Safety contract of every function here: the caller checked the CPU feature and
//! the buffer sizes (`super::assert_buffers`), so all unaligned loads and stores
//! stay inside their slices.

use std::arch::x86_64::*;

use super::{scalar, BandScratch, Geometry, RowPair, LANE_GROUP, NONE};

// ----------------------------------------------------------------------------- AVX2

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn absdiff16_avx2(lv: __m128i, p: *const u8) -> __m256i {
    let rv = _mm_loadu_si128(p as *const __m128i);
    _mm256_cvtepu8_epi16(_mm_or_si128(_mm_subs_epu8(lv, rv), _mm_subs_epu8(rv, lv)))
}

#[target_feature(enable = "avx2")]
pub(crate) unsafe fn add_row_avx2(g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let hp = hsad.as_mut_ptr();
    for c in -rad..g.width as isize + rad {
        let lv = _mm_set1_epi8(l[g.left_index(c)] as i8);
        let rp = r.as_ptr().add(g.right_base(c));
        let col = hp.add((c + rad) as usize * lanes);
        for o in (0..lanes).step_by(LANE_GROUP) {
            let h = _mm256_loadu_si256(col.add(o) as *const __m256i);
            let h = _mm256_add_epi16(h, absdiff16_avx2(lv, rp.add(o)));
            _mm256_storeu_si256(col.add(o) as *mut __m256i, h);
        }
    }
}

/// Vertical update of column c; returns nothing, writes hsad.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn update_column_avx2(g: &Geometry, rows: &RowPair<'_>, c: isize, col: *mut u16) {
    let li = g.left_index(c);
    let ln = _mm_set1_epi8(rows.lnew[li] as i8);
    let lo = _mm_set1_epi8(rows.lold[li] as i8);
    let base = g.right_base(c);
    let rn = rows.rnew.as_ptr().add(base);
    let ro = rows.rold.as_ptr().add(base);
    for o in (0..g.lanes).step_by(LANE_GROUP) {
        let h = _mm256_loadu_si256(col.add(o) as *const __m256i);
        let h = _mm256_sub_epi16(h, absdiff16_avx2(lo, ro.add(o)));
        let h = _mm256_add_epi16(h, absdiff16_avx2(ln, rn.add(o)));
        _mm256_storeu_si256(col.add(o) as *mut __m256i, h);
    }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn hmin_avx2(v: __m256i) -> u16 {
    let m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    _mm_extract_epi16(_mm_minpos_epu16(m), 0) as u16
}

#[target_feature(enable = "avx2")]
pub(crate) unsafe fn match_row_avx2(g: &Geometry, rows: &RowPair<'_>, s: &mut BandScratch) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let w = g.width;
    let hp = s.hsad.as_mut_ptr();
    let sums = s.sums.as_mut_ptr();
    let costs = s.costs.as_mut_ptr();
    let rmin = s.rmin.as_mut_ptr();
    let ridx = s.ridx.as_mut_ptr();
    let tvals = s.tvals.as_ptr();
    let padmask = s.padmask.as_ptr();
    let right_cols = g.right_columns();
    let ones = _mm256_set1_epi16(-1);
    let iota = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);

    s.sums.fill(0);
    for c in -rad..rad {
        let col = hp.add((c + rad) as usize * lanes);
        update_column_avx2(g, rows, c, col);
        for o in (0..lanes).step_by(LANE_GROUP) {
            let v = _mm256_add_epi16(
                _mm256_loadu_si256(sums.add(o) as *const __m256i),
                _mm256_loadu_si256(col.add(o) as *const __m256i),
            );
            _mm256_storeu_si256(sums.add(o) as *mut __m256i, v);
        }
    }
    s.rmin.fill(NONE);
    s.ridx.fill(NONE);
    s.row.right.fill(NONE);
    for x in 0..w {
        let c = x as isize + rad;
        let add = hp.add((c + rad) as usize * lanes);
        let sub = hp.add(x * lanes);
        update_column_avx2(g, rows, c, add);
        let interior = g.is_interior(x);
        let (kmin, kmax) = g.lane_range(x);
        let vkmin = _mm256_set1_epi16(kmin as i16);
        let vkmax = _mm256_set1_epi16(kmax as i16);
        // running minimum and, per lane position, the first lane index reaching it
        let mut vmin = ones;
        let mut vidx = ones;
        for o in (0..lanes).step_by(LANE_GROUP) {
            let sv = _mm256_add_epi16(
                _mm256_loadu_si256(sums.add(o) as *const __m256i),
                _mm256_loadu_si256(add.add(o) as *const __m256i),
            );
            let k = _mm256_add_epi16(iota, _mm256_set1_epi16(o as i16));
            let mask = if interior {
                _mm256_loadu_si256(padmask.add(o) as *const __m256i)
            } else {
                _mm256_or_si256(_mm256_cmpgt_epi16(vkmin, k), _mm256_cmpgt_epi16(k, vkmax))
            };
            let cv = _mm256_or_si256(sv, mask);
            _mm256_storeu_si256(costs.add(o) as *mut __m256i, cv);
            let next = _mm256_sub_epi16(sv, _mm256_loadu_si256(sub.add(o) as *const __m256i));
            _mm256_storeu_si256(sums.add(o) as *mut __m256i, next);
            let mn = _mm256_min_epu16(vmin, cv);
            // keep the earlier index where the minimum did not change (first lane on ties)
            vidx = _mm256_blendv_epi8(k, vidx, _mm256_cmpeq_epi16(mn, vmin));
            vmin = mn;
        }
        let best = hmin_avx2(vmin);
        let kb = if best == NONE {
            usize::MAX
        } else {
            // smallest lane index among the lane positions holding the minimum
            let at_min = _mm256_cmpeq_epi16(vmin, _mm256_set1_epi16(best as i16));
            usize::from(hmin_avx2(_mm256_blendv_epi8(ones, vidx, at_min)))
        };
        store_winner_avx2(x, s, kb, best, iota);
        if x >= right_cols {
            continue;
        }
        // right-image winners
        for o in (0..lanes).step_by(LANE_GROUP) {
            let a = _mm256_loadu_si256(rmin.add(o) as *const __m256i);
            let b = _mm256_loadu_si256(rmin.add(o + LANE_GROUP) as *const __m256i);
            let m = _mm256_alignr_epi8(_mm256_permute2x128_si256(a, b, 0x21), a, 2);
            let a = _mm256_loadu_si256(ridx.add(o) as *const __m256i);
            let b = _mm256_loadu_si256(ridx.add(o + LANE_GROUP) as *const __m256i);
            let i = _mm256_alignr_epi8(_mm256_permute2x128_si256(a, b, 0x21), a, 2);
            let cv = _mm256_loadu_si256(costs.add(o) as *const __m256i);
            let mn = _mm256_min_epu16(m, cv);
            let keep = _mm256_cmpeq_epi16(mn, m);
            let t = _mm256_loadu_si256(tvals.add(o) as *const __m256i);
            _mm256_storeu_si256(rmin.add(o) as *mut __m256i, mn);
            _mm256_storeu_si256(ridx.add(o) as *mut __m256i, _mm256_blendv_epi8(t, i, keep));
        }
        let j = g.right_of_lane0(x);
        if (0..w as isize).contains(&j) {
            s.row.right[j as usize] = *ridx;
        }
    }
    scalar::flush_right(g, s);
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_winner_avx2(x: usize, s: &mut BandScratch, kb: usize, best: u16, iota: __m256i) {
    let lanes = s.costs.len();
    if kb == usize::MAX {
        scalar::store_winner(x, s, lanes, kb, best);
        return;
    }
    let costs = s.costs.as_ptr();
    let lo = kb as i16 - 2;
    let hi = kb as i16 + 2;
    let mut vmin = _mm256_set1_epi16(-1);
    for o in (0..lanes).step_by(LANE_GROUP) {
        let mut cv = _mm256_loadu_si256(costs.add(o) as *const __m256i);
        if o + LANE_GROUP > kb.saturating_sub(1) && o <= kb + 1 {
            let k = _mm256_add_epi16(iota, _mm256_set1_epi16(o as i16));
            let ex = _mm256_and_si256(
                _mm256_cmpgt_epi16(k, _mm256_set1_epi16(lo)),
                _mm256_cmpgt_epi16(_mm256_set1_epi16(hi), k),
            );
            cv = _mm256_or_si256(cv, ex);
        }
        vmin = _mm256_min_epu16(vmin, cv);
    }
    let row = &mut s.row;
    row.best[x] = (lanes - 1 - kb) as u16;
    row.cost[x] = best;
    row.cost_dm1[x] = if kb + 1 < lanes {
        *costs.add(kb + 1)
    } else {
        NONE
    };
    row.cost_dp1[x] = if kb > 0 { *costs.add(kb - 1) } else { NONE };
    row.second[x] = hmin_avx2(vmin);
}

// --------------------------------------------------------------------------- SSE4.1

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn absdiff8x2_sse(lv: __m128i, p: *const u8) -> (__m128i, __m128i) {
    let rv = _mm_loadu_si128(p as *const __m128i);
    let d = _mm_or_si128(_mm_subs_epu8(lv, rv), _mm_subs_epu8(rv, lv));
    let z = _mm_setzero_si128();
    (_mm_unpacklo_epi8(d, z), _mm_unpackhi_epi8(d, z))
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn ld(p: *const u16) -> __m128i {
    _mm_loadu_si128(p as *const __m128i)
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn st(p: *mut u16, v: __m128i) {
    _mm_storeu_si128(p as *mut __m128i, v)
}

#[target_feature(enable = "sse4.1")]
pub(crate) unsafe fn add_row_sse41(g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let hp = hsad.as_mut_ptr();
    for c in -rad..g.width as isize + rad {
        let lv = _mm_set1_epi8(l[g.left_index(c)] as i8);
        let rp = r.as_ptr().add(g.right_base(c));
        let col = hp.add((c + rad) as usize * lanes);
        for o in (0..lanes).step_by(LANE_GROUP) {
            let (a, b) = absdiff8x2_sse(lv, rp.add(o));
            st(col.add(o), _mm_add_epi16(ld(col.add(o)), a));
            st(col.add(o + 8), _mm_add_epi16(ld(col.add(o + 8)), b));
        }
    }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn update_column_sse41(g: &Geometry, rows: &RowPair<'_>, c: isize, col: *mut u16) {
    let li = g.left_index(c);
    let ln = _mm_set1_epi8(rows.lnew[li] as i8);
    let lo = _mm_set1_epi8(rows.lold[li] as i8);
    let base = g.right_base(c);
    let rn = rows.rnew.as_ptr().add(base);
    let ro = rows.rold.as_ptr().add(base);
    for o in (0..g.lanes).step_by(LANE_GROUP) {
        let (na, nb) = absdiff8x2_sse(ln, rn.add(o));
        let (oa, ob) = absdiff8x2_sse(lo, ro.add(o));
        st(
            col.add(o),
            _mm_add_epi16(_mm_sub_epi16(ld(col.add(o)), oa), na),
        );
        st(
            col.add(o + 8),
            _mm_add_epi16(_mm_sub_epi16(ld(col.add(o + 8)), ob), nb),
        );
    }
}

#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn hmin_sse(v: __m128i) -> u16 {
    _mm_extract_epi16(_mm_minpos_epu16(v), 0) as u16
}

#[target_feature(enable = "sse4.1")]
pub(crate) unsafe fn match_row_sse41(g: &Geometry, rows: &RowPair<'_>, s: &mut BandScratch) {
    const HALF: usize = 8;
    let lanes = g.lanes;
    let rad = g.radius as isize;
    let w = g.width;
    let hp = s.hsad.as_mut_ptr();
    let sums = s.sums.as_mut_ptr();
    let costs = s.costs.as_mut_ptr();
    let rmin = s.rmin.as_mut_ptr();
    let ridx = s.ridx.as_mut_ptr();
    let tvals = s.tvals.as_ptr();
    let padmask = s.padmask.as_ptr();
    let right_cols = g.right_columns();
    let ones = _mm_set1_epi16(-1);
    let iota = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);

    s.sums.fill(0);
    for c in -rad..rad {
        let col = hp.add((c + rad) as usize * lanes);
        update_column_sse41(g, rows, c, col);
        for o in (0..lanes).step_by(HALF) {
            st(sums.add(o), _mm_add_epi16(ld(sums.add(o)), ld(col.add(o))));
        }
    }
    s.rmin.fill(NONE);
    s.ridx.fill(NONE);
    s.row.right.fill(NONE);
    for x in 0..w {
        let c = x as isize + rad;
        let add = hp.add((c + rad) as usize * lanes);
        let sub = hp.add(x * lanes);
        update_column_sse41(g, rows, c, add);
        let interior = g.is_interior(x);
        let (kmin, kmax) = g.lane_range(x);
        let vkmin = _mm_set1_epi16(kmin as i16);
        let vkmax = _mm_set1_epi16(kmax as i16);
        let mut vmin = ones;
        for o in (0..lanes).step_by(HALF) {
            let sv = _mm_add_epi16(ld(sums.add(o)), ld(add.add(o)));
            let mask = if interior {
                ld(padmask.add(o))
            } else {
                let k = _mm_add_epi16(iota, _mm_set1_epi16(o as i16));
                _mm_or_si128(_mm_cmpgt_epi16(vkmin, k), _mm_cmpgt_epi16(k, vkmax))
            };
            let cv = _mm_or_si128(sv, mask);
            st(costs.add(o), cv);
            st(sums.add(o), _mm_sub_epi16(sv, ld(sub.add(o))));
            vmin = _mm_min_epu16(vmin, cv);
        }
        let best = hmin_sse(vmin);
        let mut kb = usize::MAX;
        if best != NONE {
            let vb = _mm_set1_epi16(best as i16);
            for o in (0..lanes).step_by(HALF) {
                let m = _mm_movemask_epi8(_mm_cmpeq_epi16(ld(costs.add(o)), vb)) as u32;
                if m != 0 {
                    kb = o + (m.trailing_zeros() / 2) as usize;
                    break;
                }
            }
        }
        if kb == usize::MAX {
            scalar::store_winner(x, s, lanes, kb, best);
        } else {
            let lo = kb as i16 - 2;
            let hi = kb as i16 + 2;
            let mut vmin2 = ones;
            for o in (0..lanes).step_by(HALF) {
                let mut cv = ld(costs.add(o));
                if o + HALF > kb.saturating_sub(1) && o <= kb + 1 {
                    let k = _mm_add_epi16(iota, _mm_set1_epi16(o as i16));
                    let ex = _mm_and_si128(
                        _mm_cmpgt_epi16(k, _mm_set1_epi16(lo)),
                        _mm_cmpgt_epi16(_mm_set1_epi16(hi), k),
                    );
                    cv = _mm_or_si128(cv, ex);
                }
                vmin2 = _mm_min_epu16(vmin2, cv);
            }
            let row = &mut s.row;
            row.best[x] = (lanes - 1 - kb) as u16;
            row.cost[x] = best;
            row.cost_dm1[x] = if kb + 1 < lanes {
                *costs.add(kb + 1)
            } else {
                NONE
            };
            row.cost_dp1[x] = if kb > 0 { *costs.add(kb - 1) } else { NONE };
            row.second[x] = hmin_sse(vmin2);
        }
        if x >= right_cols {
            continue;
        }
        for o in (0..lanes).step_by(HALF) {
            let m = _mm_alignr_epi8(ld(rmin.add(o + HALF)), ld(rmin.add(o)), 2);
            let i = _mm_alignr_epi8(ld(ridx.add(o + HALF)), ld(ridx.add(o)), 2);
            let cv = ld(costs.add(o));
            let mn = _mm_min_epu16(m, cv);
            let keep = _mm_cmpeq_epi16(mn, m);
            st(rmin.add(o), mn);
            st(ridx.add(o), _mm_blendv_epi8(ld(tvals.add(o)), i, keep));
        }
        let j = g.right_of_lane0(x);
        if (0..w as isize).contains(&j) {
            s.row.right[j as usize] = *ridx;
        }
    }
    scalar::flush_right(g, s);
}
