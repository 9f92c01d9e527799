//! Frame geometry and the per-row kernel results: the layout shared by the SAD kernel,
//! the per-row post-processing, texture sums and edge refinement (none of which this
//! module depends on).

/// Marks "no value" in the u16 row outputs (winner index, right winner, costs).
pub(crate) const NONE: u16 = u16::MAX;
/// Disparities per SIMD lane set.
pub(crate) const LANE_GROUP: usize = 16;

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

    /// Lanes per column of the cost matrix `KernelScratch::cmat` (two NONE groups
    /// past the lanes: the AVX-512 diagonal reads 32 lanes).
    pub fn cost_stride(&self) -> usize {
        self.lanes + 2 * LANE_GROUP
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
