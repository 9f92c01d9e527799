//! The SAD kernel: per row of a band, column sums of |L - R| are updated
//! incrementally over the whole disparity vector (OpenCV's scheme), the horizontal
//! window sum runs along x, and winner-take-all, the runner-up and the right-image
//! winners (for the left-right check) are extracted. Costs are u16, lanes are
//! reversed disparities (lane `k` <-> d = min + lanes - 1 - k) so that the right
//! pixels of one column are contiguous.
//!
//! [`scalar`] defines the truth; [`x86`] holds AVX2 and SSE4.1 versions and [`portable`]
//! a compiler-vectorised version (NEON on aarch64) that must produce the same integers,
//! bit for bit. [`scratch`] holds their buffers; the frame layout they share with the
//! rest of the matcher is [`crate::geometry`].
//!
//! Module graph: this file dispatches to `scalar`, `portable` and `x86`; those use
//! `scratch`, `geometry` (and `portable`, `x86` the scalar kernel), never this file.

pub(crate) mod portable;
pub(crate) mod scalar;
pub(crate) mod scratch;
#[cfg(target_arch = "x86_64")]
pub(crate) mod x86;

pub(crate) use scratch::{KernelScratch, RowPair};

use crate::geometry::{Geometry, LANE_GROUP};
use crate::simd::Simd;

/// hsad += |L - R| of one row pair, with the chosen instruction set.
pub(crate) fn add_row(simd: Simd, g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    assert_buffers(g, l, r, hsad);
    match simd {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 | Simd::Avx512 => {
            // SAFETY: AVX2 support was checked when the matcher chose `simd`; buffer
            // sizes were checked by `assert_buffers`.
            unsafe { x86::add_row_avx2(g, l, r, hsad) }
        }
        #[cfg(target_arch = "x86_64")]
        Simd::Sse41 => {
            // SAFETY: as above, for SSE4.1.
            unsafe { x86::add_row_sse41(g, l, r, hsad) }
        }
        _ => scalar::add_row(g, l, r, hsad),
    }
}

/// Advances the column sums by one row and fills `s.row`.
pub(crate) fn match_row(simd: Simd, g: &Geometry, rows: &RowPair<'_>, s: &mut KernelScratch) {
    assert_buffers(g, rows.lnew, rows.rnew, &s.hsad);
    assert_buffers(g, rows.lold, rows.rold, &s.hsad);
    assert!(s.sums.len() == g.lanes && s.rmin.len() == g.lanes + LANE_GROUP);
    assert!(s.cmat.len() == (g.width + 1) * g.cost_stride() && s.row.right.len() == g.width);
    match simd {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 | Simd::Avx512 => {
            // SAFETY: AVX2 (and with Avx512, AVX-512 BW and VL) support was checked when the
            // matcher chose `simd`; buffer sizes were checked above.
            unsafe { x86::match_row_avx2(g, rows, s, simd == Simd::Avx512) }
        }
        #[cfg(target_arch = "x86_64")]
        Simd::Sse41 => {
            // SAFETY: as above, for SSE4.1.
            unsafe { x86::match_row_sse41(g, rows, s) }
        }
        Simd::Portable => portable::match_row(g, rows, s),
        _ => scalar::match_row(g, rows, s),
    }
}

/// The SIMD code indexes without bounds checks: these sizes make every index valid.
fn assert_buffers(g: &Geometry, l: &[u8], r: &[u8], hsad: &[u16]) {
    assert!(
        g.lanes.trailing_zeros() >= LANE_GROUP.trailing_zeros()
            && g.lanes >= g.range
            && g.range > 0
    );
    assert!(l.len() == g.stride() && r.len() == g.stride());
    assert!(hsad.len() == g.columns() * g.lanes);
    let rad = g.radius as isize;
    assert!(g.left_index(-rad) < l.len() && g.left_index(g.width as isize + rad - 1) < l.len());
    assert!(g.right_base(g.width as isize + rad - 1) + g.lanes <= r.len());
    assert!(g.pad as isize - rad - g.min_disparity as isize - g.lanes as isize + 1 >= 0);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::NONE;

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    fn rows_of(g: &Geometry, rng: &mut Rng, max: u64) -> Vec<u8> {
        (0..g.stride()).map(|_| rng.below(max + 1) as u8).collect()
    }

    /// Every SIMD kernel produces exactly the scalar integers (costs, winners,
    /// runner-up, right winners), including ties from a small value range.
    #[test]
    fn simd_kernels_equal_scalar_kernel_on_random_rows() {
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        let simds: Vec<Simd> = [Simd::Portable, Simd::Sse41, Simd::Avx2, Simd::Avx512]
            .into_iter()
            .filter(|s| s.is_supported())
            .collect();
        for case in 0..300 {
            let mut width = 16 + rng.below(80) as usize;
            let radius = 2 + rng.below(9) as usize;
            let mut range = 1 + rng.below(width as u64) as usize;
            if case % 4 == 0 {
                // a whole number of lane groups: the AVX2 kernel's unrolled interior
                range = LANE_GROUP * (1 + rng.below(8) as usize);
                width = range + rng.below(60) as usize;
            }
            let min_d = rng.below(17) as i32 - 8;
            let g = Geometry::new(width, radius, min_d, range).with_full_right(case % 2 == 0);
            // small value ranges make ties (and equal costs) frequent
            let max = [3u64, 20, 126][case % 3];
            let init: Vec<(Vec<u8>, Vec<u8>)> = (0..3)
                .map(|_| (rows_of(&g, &mut rng, max), rows_of(&g, &mut rng, max)))
                .collect();
            let step = [rows_of(&g, &mut rng, max), rows_of(&g, &mut rng, max)];
            let pair = RowPair {
                lnew: &step[0],
                rnew: &step[1],
                lold: &init[0].0,
                rold: &init[0].1,
            };
            let run = |simd: Simd| {
                let mut s = KernelScratch::default();
                s.prepare(&g);
                for (l, r) in &init {
                    add_row(simd, &g, l, r, &mut s.hsad);
                }
                match_row(simd, &g, &pair, &mut s);
                let r = &s.row;
                (
                    s.hsad.clone(),
                    [
                        r.best.clone(),
                        r.cost.clone(),
                        r.cost_dm1.clone(),
                        r.cost_dp1.clone(),
                        r.second.clone(),
                        r.right.clone(),
                    ],
                )
            };
            let truth = run(Simd::Scalar);
            assert!(
                truth.1[0].iter().any(|&b| b != NONE),
                "case {case}: no winner at all"
            );
            for &simd in &simds {
                assert!(
                    run(simd) == truth,
                    "case {case} {simd:?} {g:?}: SIMD differs from scalar"
                );
            }
            // Without the full check, the right winners the border can point at
            // are still complete.
            if !g.full_right {
                let full = {
                    let mut s = KernelScratch::default();
                    let gf = g.with_full_right(true);
                    s.prepare(&gf);
                    for (l, r) in &init {
                        add_row(Simd::Scalar, &gf, l, r, &mut s.hsad);
                    }
                    match_row(Simd::Scalar, &gf, &pair, &mut s);
                    s.row.right
                };
                let reach =
                    (g.border_end() as i64 - i64::from(g.min_disparity)).clamp(0, width as i64);
                let reach = reach as usize;
                assert_eq!(
                    truth.1[5][..reach],
                    full[..reach],
                    "case {case} {g:?}: border right winners incomplete"
                );
            }
        }
    }
}
