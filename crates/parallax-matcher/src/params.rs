//! Matcher parameters (ROS `stereo_image_proc` names) and their validation.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::MatchError;
pub use crate::sgm::params::{Algorithm, SgmParams, SgmPaths};

/// Most matcher threads accepted: a typo like `--threads 100000` must not spawn a pool
/// of that size.
pub const THREADS_MAX: usize = 256;
/// Smallest and largest correlation window side.
pub const WINDOW_MIN: usize = 5;
/// Largest correlation window side (keeps every SAD inside 16 bits).
pub const WINDOW_MAX: usize = 21;
/// Smallest and largest prefilter window (normalised-response prefilter).
pub const PREFILTER_SIZE_MIN: usize = 5;
/// Largest prefilter window.
pub const PREFILTER_SIZE_MAX: usize = 255;
/// Largest prefilter cap: prefiltered pixels lie in `0..=2*cap`, so a 21x21 SAD fits u16.
pub const PREFILTER_CAP_MAX: u8 = 63;
/// Largest |disparity| representable in the 1/8-pixel i16 fixed-point output.
pub const DISPARITY_ABS_MAX: i32 = 4000;

/// The prefilter applied to both images before matching.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Prefilter {
    /// Laplacian of Gaussian (SVS): 5x5 binomial Gaussian (sigma 1 px), then the
    /// 4-neighbour Laplacian, scaled and capped.
    Log,
    /// OpenCV `PREFILTER_NORMALIZED_RESPONSE`: centre-weighted 3x3 cross minus the
    /// `prefilter_size` box mean, capped.
    Normalized,
    /// OpenCV `PREFILTER_XSOBEL` (its default): horizontal 3x3 Sobel, capped.
    #[default]
    Xsobel,
}

/// Sub-pixel interpolation of the SAD minimum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Subpixel {
    /// Fit a parabola through the minimum and its two neighbours.
    Parabola,
    /// Fit two lines of equal and opposite slope (a "V"): the natural model of a SAD
    /// cost, and what OpenCV StereoBM uses.
    #[default]
    Equiangular,
}

/// Which left-right consistency test `lr_max_diff` drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LrCheck {
    /// OpenCV `disp12MaxDiff`: the cheapest left pixel claiming each right pixel
    /// defines its disparity (cheap; misses most occlusion errors).
    Claims,
    /// SVS: additionally, the right image's own winner over its full range at
    /// x - d must lie within `lr_max_diff` (removes occluded and mismatched pixels;
    /// costs one extra vector pass per pixel).
    #[default]
    Full,
}

/// Matcher parameters, named after ROS `stereo_image_proc` where it has a name.
///
/// Build with `MatcherParams { field: value, ..MatcherParams::default() }` so that new
/// fields keep your code compiling.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MatcherParams {
    /// Odd window side of the SAD correlation (5..=21).
    pub correlation_window_size: usize,
    /// Smallest disparity searched (pixels).
    pub min_disparity: i32,
    /// Number of disparities searched: [min, min + range).
    pub disparity_range: usize,
    /// Worker threads (0 = rayon default, one per core; at most [`THREADS_MAX`]).
    pub threads: usize,
    /// Prefilter kind.
    pub prefilter: Prefilter,
    /// Odd window of the normalised-response prefilter (5..=255); unused by the others.
    pub prefilter_size: usize,
    /// Prefilter output is clamped to [-cap, cap] (1..=63).
    pub prefilter_cap: u8,
    /// Reject a pixel whose window texture (sum of |prefiltered - cap|) is below this.
    pub texture_threshold: u32,
    /// Reject a pixel when a disparity other than the winner and its two neighbours
    /// costs at most (1 + ratio/100) times the winner (percent, OpenCV semantics).
    pub uniqueness_ratio: u32,
    /// Speckle filter: connected regions of at most this many pixels are removed (0 = off).
    pub speckle_size: usize,
    /// Speckle filter: neighbours within this many pixels belong to one region.
    pub speckle_range_px: f32,
    /// Left-right check: largest allowed |d_left - d_right| in whole pixels; negative = off.
    pub lr_max_diff: i32,
    /// Left-right check kind (claims as OpenCV, or full as SVS).
    pub lr_check: LrCheck,
    /// Sub-pixel interpolation.
    pub subpixel: Subpixel,
    /// Edge refinement against foreground fattening (see the `edges` module): pixels
    /// next to a depth edge or a run end that the evidence of their own columns does
    /// not support become invalid. Off gives the plain SVS / StereoBM filters.
    pub refine_edges: bool,
    /// Which matcher runs: block matching (the fields above) or semi-global matching
    /// (`sgm`, plus the shared range, threads, uniqueness, left-right and speckle fields).
    pub algorithm: Algorithm,
    /// Semi-global matching settings (used when `algorithm` is [`Algorithm::Sgm`]).
    pub sgm: SgmParams,
}

impl Default for MatcherParams {
    fn default() -> Self {
        Self {
            correlation_window_size: 9,
            min_disparity: 0,
            disparity_range: 64,
            threads: 1,
            prefilter: Prefilter::Xsobel,
            prefilter_size: 9,
            prefilter_cap: 31,
            texture_threshold: 10,
            uniqueness_ratio: 15,
            speckle_size: 100,
            speckle_range_px: 2.0,
            lr_max_diff: 1,
            lr_check: LrCheck::Full,
            subpixel: Subpixel::Equiangular,
            refine_edges: true,
            algorithm: Algorithm::Bm,
            sgm: SgmParams::default(),
        }
    }
}

impl MatcherParams {
    /// Semi-global matching with its own defaults (chosen on the ground truth of
    /// `../shared/data` and the rendered rock fields, see `docs/sgm.md`): uniqueness 4 %
    /// (StereoSGBM's usual 10 % left a third fewer pixels at sensor noise σ 12), left-right
    /// 1 px, speckle 100 px / 2 px as OpenCV StereoSGBM's usual settings.
    pub fn sgm() -> Self {
        Self {
            algorithm: Algorithm::Sgm,
            uniqueness_ratio: SGM_UNIQUENESS_RATIO,
            ..Self::default()
        }
    }

    /// Semi-global matching for single-frame terrain maps: [`Self::sgm`] with uniqueness 7 %
    /// ([`SGM_MAPPING_UNIQUENESS_RATIO`]). A map turns each wrongly matched pixel into a point
    /// that can raise a phantom obstacle, where a disparity map's score only counts it: on
    /// 12 sets of rendered rock fields the terrain defaults met every single-frame target
    /// on 10 sets with 7 % (no false alarm over its limit) and then on both of two fresh
    /// sets, with 4 % on 10 (false alarms over the limit on two scenes), with 10 % on 9
    /// (terrain README, *Robust defaults*, round 9).
    pub fn sgm_for_maps() -> Self {
        Self {
            uniqueness_ratio: SGM_MAPPING_UNIQUENESS_RATIO,
            ..Self::sgm()
        }
    }
}

/// Default uniqueness ratio of semi-global matching for terrain maps (percent).
pub const SGM_MAPPING_UNIQUENESS_RATIO: u32 = 7;

/// Default uniqueness ratio of semi-global matching (percent).
pub const SGM_UNIQUENESS_RATIO: u32 = 4;

fn param_err(name: &'static str, value: impl ToString, allowed: &str) -> MatchError {
    MatchError::Param {
        name,
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

impl MatcherParams {
    /// Checks every parameter on its own (image-size checks happen per frame): the
    /// shared ones, then those of `algorithm`.
    pub fn validate(&self) -> Result<(), MatchError> {
        self.validate_shared()?;
        match self.algorithm {
            Algorithm::Bm => self.validate_block(),
            Algorithm::Sgm => self.sgm.validate(),
        }
    }

    /// The block matcher's own fields.
    pub(crate) fn validate_block(&self) -> Result<(), MatchError> {
        let w = self.correlation_window_size;
        if !(WINDOW_MIN..=WINDOW_MAX).contains(&w) || w & 1 == 0 {
            return Err(param_err(
                "correlation_window_size",
                w,
                "an odd number in 5..=21",
            ));
        }
        let p = self.prefilter_size;
        if !(PREFILTER_SIZE_MIN..=PREFILTER_SIZE_MAX).contains(&p) || p & 1 == 0 {
            return Err(param_err("prefilter_size", p, "an odd number in 5..=255"));
        }
        if self.prefilter_cap == 0 || self.prefilter_cap > PREFILTER_CAP_MAX {
            return Err(param_err("prefilter_cap", self.prefilter_cap, "1..=63"));
        }
        Ok(())
    }

    /// The fields both matchers use: range, threads, speckle.
    pub(crate) fn validate_shared(&self) -> Result<(), MatchError> {
        if self.disparity_range == 0 {
            return Err(param_err("disparity_range", 0, "at least 1"));
        }
        if self.threads > THREADS_MAX {
            return Err(param_err(
                "threads",
                self.threads,
                "0 (one per core) to 256: each thread gets its own band of rows and buffers",
            ));
        }
        let max_d = i64::from(self.min_disparity) + self.disparity_range as i64 - 1;
        let lim = i64::from(DISPARITY_ABS_MAX);
        if i64::from(self.min_disparity) < -lim || max_d > lim {
            return Err(param_err(
                "min_disparity/disparity_range",
                format!("[{}, {}]", self.min_disparity, max_d),
                "disparities must lie in [-4000, 4000] (1/8-px i16 output)",
            ));
        }
        if !(self.speckle_range_px.is_finite() && self.speckle_range_px >= 0.0) {
            return Err(param_err(
                "speckle_range",
                self.speckle_range_px,
                "a finite number of pixels >= 0",
            ));
        }
        Ok(())
    }

    /// Window radius (half side, rounded down).
    pub fn radius(&self) -> usize {
        self.correlation_window_size / 2
    }

    /// Rows of the prefilter's support above and below its centre row.
    pub fn prefilter_radius(&self) -> usize {
        match self.prefilter {
            Prefilter::Xsobel => 1,
            Prefilter::Normalized => self.prefilter_size / 2,
            // 5x5 Gaussian of rows y - 1 ..= y + 1 (the Laplacian's neighbours)
            Prefilter::Log => 3,
        }
    }

    /// The image rows that computing disparity rows `rows` of an image `height` rows tall
    /// reads: the window's and the prefilter's margins (and at least a window's height,
    /// so the rows alone pass the size checks). Matching the crop of these rows, with
    /// `rows` shifted by its start, gives the same disparities bit for bit: this is what
    /// a distributed host sends each worker instead of the whole pair.
    pub fn input_rows(&self, rows: Range<usize>, height: usize) -> Range<usize> {
        if self.algorithm == Algorithm::Sgm {
            // the band's context rows (one more for the median), and the census window
            // and the gradient's 3x3 Sobel around them
            let margin = self.sgm.band_overlap_rows + 1 + self.sgm.census_radius().1.max(1);
            return rows.start.saturating_sub(margin)..(rows.end + margin).min(height);
        }
        let margin = self.radius() + 1 + self.prefilter_radius();
        let end = (rows.end + margin).min(height);
        let start = rows.start.saturating_sub(margin).min(end);
        let short = self.correlation_window_size.saturating_sub(end - start);
        let end = (end + short).min(height);
        let start = start.saturating_sub(self.correlation_window_size.saturating_sub(end - start));
        start..end
    }
}
