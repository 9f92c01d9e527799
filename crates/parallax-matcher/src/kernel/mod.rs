//! The SAD kernel: per row of a band, column sums of |L - R| are updated
//! incrementally over the whole disparity vector (OpenCV's scheme), the horizontal
//! window sum runs along x, and winner-take-all, the runner-up and the right-image
//! winners (for the left-right check) are extracted. Costs are u16, lanes are
//! reversed disparities (lane `k` <-> d = min + lanes - 1 - k) so that the right
//! pixels of one column are contiguous.
//!
//! [`scalar`] defines the truth; [`x86`] holds AVX2 and SSE4.1 versions and [`portable`]
//! a compiler-vectorised version (NEON on aarch64) that must produce the same integers,
//! bit for bit.

pub(crate) mod portable;
pub(crate) mod scalar;
#[cfg(target_arch = "x86_64")]
pub(crate) mod x86;

use std::sync::OnceLock;

/// Marks "no value" in the u16 row outputs (winner index, right winner, costs).
pub(crate) const NONE: u16 = u16::MAX;
/// Disparities per SIMD lane set.
pub(crate) const LANE_GROUP: usize = 16;

/// Instruction set used by the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// Portable scalar code: the reference.
    Scalar,
    /// Portable lane-group loops that the compiler vectorises for the target's baseline
    /// SIMD (NEON on aarch64, SSE2 on x86_64): the default without a `std::arch` kernel.
    Portable,
    /// x86_64 SSE4.1 (two 128-bit halves per 16 disparities).
    Sse41,
    /// x86_64 AVX2 (16 disparities per register).
    Avx2,
}

impl Simd {
    /// The best instruction set of this CPU, probed once and cached.
    pub fn detect() -> Simd {
        static BEST: OnceLock<Simd> = OnceLock::new();
        *BEST.get_or_init(probe)
    }

    /// Whether this CPU can run `self`.
    pub fn is_supported(self) -> bool {
        match self {
            Simd::Scalar | Simd::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Sse41 => std::arch::is_x86_feature_detected!("sse4.1"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

fn probe() -> Simd {
    [Simd::Avx2, Simd::Sse41]
        .into_iter()
        .find(|s| s.is_supported())
        .unwrap_or(Simd::Portable)
}

/// Sizes shared by the kernel and its buffers for one frame geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Geometry {
    pub width: usize,
    pub radius: usize,
    pub min_disparity: i32,
    /// Disparities searched.
    pub range: usize,
    /// `range` rounded up to a multiple of [`LANE_GROUP`].
    pub lanes: usize,
    /// Padding on each side of every prefiltered row.
    pub pad: usize,
    /// Whether the right-image winner is searched at every column (full
    /// left-right check) or only where the left border truncates the range.
    pub full_right: bool,
}

impl Geometry {
    pub fn new(width: usize, radius: usize, min_disparity: i32, range: usize) -> Self {
        let lanes = range.div_ceil(LANE_GROUP) * LANE_GROUP;
        let pad = radius + min_disparity.unsigned_abs() as usize + lanes + LANE_GROUP;
        Self {
            width,
            radius,
            min_disparity,
            range,
            lanes,
            pad,
            full_right: true,
        }
    }

    /// The same geometry with the right-image winners searched everywhere
    /// (`full`) or only for the truncated left border.
    pub fn with_full_right(self, full: bool) -> Self {
        Self {
            full_right: full,
            ..self
        }
    }

    /// Bytes of one padded prefiltered row.
    pub fn stride(&self) -> usize {
        self.width + 2 * self.pad
    }

    /// Columns of the column-sum buffer: [-radius, width + radius).
    pub fn columns(&self) -> usize {
        self.width + 2 * self.radius
    }

    /// Index in a padded right row of lane 0 for column `c` (may be any c in
    /// [-radius, width + radius)).
    #[inline]
    pub fn right_base(&self, c: isize) -> usize {
        (self.pad as isize + c - self.min_disparity as isize - self.lanes as isize + 1) as usize
    }

    /// Index in a padded left row of column `c`.
    #[inline]
    pub fn left_index(&self, c: isize) -> usize {
        (self.pad as isize + c) as usize
    }

    /// Right pixel of lane 0 at column x.
    #[inline]
    pub fn right_of_lane0(&self, x: usize) -> isize {
        x as isize - self.min_disparity as isize - self.lanes as isize + 1
    }

    /// Valid lanes at column x: pad lanes are never valid and the right centre
    /// pixel x - d must lie inside the image. Returned clamped to [-1, lanes].
    #[inline]
    pub fn lane_range(&self, x: usize) -> (i32, i32) {
        let j0 = self.right_of_lane0(x) as i64;
        let lanes = self.lanes as i64;
        let kmin = (lanes - self.range as i64).max(-j0);
        let kmax = (lanes - 1).min(self.width as i64 - 1 - j0);
        (kmin.clamp(-1, lanes) as i32, kmax.clamp(-1, lanes) as i32)
    }

    /// First column where no candidate's right window reaches past the left edge;
    /// before it the search range is cut (or its last disparities compare
    /// replicated columns) and the border rules apply.
    pub fn border_end(&self) -> usize {
        let x = self.range as i64 - 1 + i64::from(self.min_disparity) + self.radius as i64;
        x.clamp(0, self.width as i64) as usize
    }

    /// The right window of candidate t at column x reaches the left image edge
    /// (its centre x - d is within `radius` of column 0).
    pub fn right_window_touches_edge(&self, x: usize, t: usize) -> bool {
        x as i64 - i64::from(self.min_disparity) - t as i64 <= self.radius as i64
    }

    /// Columns x in [0, this) run the right-image winner search: every column for
    /// the full left-right check, otherwise enough for every right pixel that a left
    /// pixel of the border ([`Self::border_end`]) can point at (right pixel j needs
    /// the left columns up to j + min + range - 1).
    #[inline]
    pub fn right_columns(&self) -> usize {
        if self.full_right {
            return self.width;
        }
        let cols = self.range as i64
            + i64::from(self.min_disparity)
            + self.lanes as i64
            + self.radius as i64;
        cols.clamp(0, self.width as i64) as usize
    }

    /// Lanes per column of the cost matrix `BandScratch::cmat` (one NONE group
    /// past the lanes).
    pub fn cost_stride(&self) -> usize {
        self.lanes + LANE_GROUP
    }

    /// True when only the pad lanes are invalid at column x.
    #[inline]
    pub fn is_interior(&self, x: usize) -> bool {
        let (kmin, kmax) = self.lane_range(x);
        kmin == (self.lanes - self.range) as i32 && kmax == self.lanes as i32 - 1
    }
}

/// Per-pixel results of one row (index x), all exact integers.
#[derive(Default)]
pub(crate) struct RowCosts {
    /// Winner as a disparity index t (d = min + t), or NONE.
    pub best: Vec<u16>,
    /// Winner cost.
    pub cost: Vec<u16>,
    /// Cost at d - 1 and d + 1 (NONE when outside the valid set).
    pub cost_dm1: Vec<u16>,
    pub cost_dp1: Vec<u16>,
    /// Smallest cost over disparities other than d - 1, d, d + 1 (NONE if none).
    pub second: Vec<u16>,
    /// Right-image winner index per right pixel (NONE if none); without the full
    /// left-right check only right pixels reachable from the truncated left border
    /// are filled.
    pub right: Vec<u16>,
}

/// Scratch of one band (one thread): column sums and the state of one row.
#[derive(Default)]
pub(crate) struct BandScratch {
    /// Column SADs, `columns * lanes`, column c at (c + radius) * lanes.
    pub hsad: Vec<u16>,
    /// Running horizontal sums (lanes).
    pub sums: Vec<u16>,
    /// Masked costs of the current pixel (lanes).
    pub costs: Vec<u16>,
    /// Running right-image minima and their indices (lanes + one all-NONE group).
    pub rmin: Vec<u16>,
    pub ridx: Vec<u16>,
    /// Disparity index of each lane (lanes - 1 - k).
    pub tvals: Vec<u16>,
    /// NONE on pad lanes, 0 elsewhere.
    pub padmask: Vec<u16>,
    /// Masked costs of every column of the row (AVX2 kernel): row x + 1 of
    /// `cost_stride()` lanes, the first row and the lanes past `lanes` stay NONE,
    /// so the diagonal right-image search needs no masks.
    pub cmat: Vec<u16>,
    /// Column texture sums and per-pixel texture of the row.
    pub htex: Vec<u16>,
    pub tex: Vec<u16>,
    pub row: RowCosts,
    pub prefilter: crate::prefilter::PrefilterScratch,
    pub lr: crate::post::LrScratch,
    pub edges: crate::edges::EdgeScratch,
}

impl BandScratch {
    /// Sizes every buffer for `g` (allocates only when `g` grows).
    pub fn prepare(&mut self, g: &Geometry) {
        let lanes = g.lanes;
        resize(&mut self.hsad, g.columns() * lanes, 0);
        resize(&mut self.sums, lanes, 0);
        resize(&mut self.costs, lanes, 0);
        resize(&mut self.rmin, lanes + LANE_GROUP, NONE);
        resize(&mut self.ridx, lanes + LANE_GROUP, NONE);
        self.tvals.clear();
        self.tvals
            .extend((0..lanes).map(|k| (lanes - 1 - k) as u16));
        self.padmask.clear();
        self.padmask
            .extend((0..lanes).map(|k| if k < lanes - g.range { NONE } else { 0 }));
        resize(&mut self.cmat, (g.width + 1) * g.cost_stride(), NONE);
        resize(&mut self.htex, g.columns(), 0);
        resize(&mut self.tex, g.width, 0);
        self.lr.prepare(g.width);
        for v in [
            &mut self.row.best,
            &mut self.row.cost,
            &mut self.row.cost_dm1,
            &mut self.row.cost_dp1,
            &mut self.row.second,
            &mut self.row.right,
        ] {
            resize(v, g.width, NONE);
        }
    }

    pub fn bytes(&self) -> usize {
        let r = &self.row;
        2 * (self.hsad.capacity()
            + self.sums.capacity()
            + self.costs.capacity()
            + self.rmin.capacity()
            + self.ridx.capacity()
            + self.tvals.capacity()
            + self.padmask.capacity()
            + self.cmat.capacity()
            + self.htex.capacity()
            + self.tex.capacity()
            + r.best.capacity()
            + r.cost.capacity()
            + r.cost_dm1.capacity()
            + r.cost_dp1.capacity()
            + r.second.capacity()
            + r.right.capacity())
            + self.prefilter.bytes()
            + self.lr.bytes()
            + self.edges.bytes()
    }
}

fn resize(v: &mut Vec<u16>, len: usize, value: u16) {
    v.clear();
    v.resize(len, value);
}

/// Rows handed to the kernel: padded prefiltered rows entering (`new`) and
/// leaving (`old`) the vertical window.
pub(crate) struct RowPair<'a> {
    pub lnew: &'a [u8],
    pub rnew: &'a [u8],
    pub lold: &'a [u8],
    pub rold: &'a [u8],
}

/// hsad += |L - R| of one row pair, with the chosen instruction set.
pub(crate) fn add_row(simd: Simd, g: &Geometry, l: &[u8], r: &[u8], hsad: &mut [u16]) {
    assert_buffers(g, l, r, hsad);
    match simd {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => {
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
pub(crate) fn match_row(simd: Simd, g: &Geometry, rows: &RowPair<'_>, s: &mut BandScratch) {
    assert_buffers(g, rows.lnew, rows.rnew, &s.hsad);
    assert_buffers(g, rows.lold, rows.rold, &s.hsad);
    assert!(s.sums.len() == g.lanes && s.rmin.len() == g.lanes + LANE_GROUP);
    assert!(s.cmat.len() == (g.width + 1) * g.cost_stride() && s.row.right.len() == g.width);
    match simd {
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => {
            // SAFETY: AVX2 support was checked when the matcher chose `simd`; buffer
            // sizes were checked above.
            unsafe { x86::match_row_avx2(g, rows, s) }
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
        let simds: Vec<Simd> = [Simd::Portable, Simd::Sse41, Simd::Avx2]
            .into_iter()
            .filter(|s| s.is_supported())
            .collect();
        for case in 0..300 {
            let width = 16 + rng.below(80) as usize;
            let radius = 2 + rng.below(9) as usize;
            let range = 1 + rng.below(width as u64) as usize;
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
                let mut s = BandScratch::default();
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
                    let mut s = BandScratch::default();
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
