//! Semi-global matching parameters (OpenCV `StereoSGBM` names where one exists) and the
//! fixed-point bounds that keep every path cost inside u16.

use serde::{Deserialize, Serialize};

use crate::error::MatchError;

/// Which disparity algorithm a [`crate::Matcher`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// SVS-style block matching ([`crate::BlockMatcher`]).
    #[default]
    Bm,
    /// Semi-global matching ([`crate::SemiGlobalMatcher`]).
    Sgm,
}

impl Algorithm {
    /// The matcher's name in captions and reports ("block matching", "SGM").
    pub fn display_name(self) -> &'static str {
        match self {
            Algorithm::Bm => "block matching",
            Algorithm::Sgm => "SGM",
        }
    }
}

/// The path set of the aggregation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SgmPaths {
    /// Eight paths (Hirschmüller's full set, OpenCV `MODE_HH`): a top-down and a
    /// bottom-up pass; keeps the band's cost volume (`rows x width x disparities` u16).
    #[default]
    Paths8,
    /// Five paths in one top-down pass (left, right, up, up-left, up-right; OpenCV
    /// `MODE_SGBM`'s set): no volume, about 40 % less time, weaker on surfaces whose
    /// only support comes from below.
    Paths5,
}

impl SgmPaths {
    /// Number of paths summed per pixel.
    pub fn count(self) -> usize {
        match self {
            SgmPaths::Paths8 => 8,
            SgmPaths::Paths5 => 5,
        }
    }
}

/// Largest census window: its `width * height - 1` bits fit one u64.
pub const CENSUS_BITS_MAX: usize = 64;
/// Largest P2: a valid path cost is at most `census bits + P2 <= 64 + 190 = 254`, so path
/// costs fit u8 (half the memory traffic of u16, twice the lanes) below the saturated 255.
pub const P2_MAX: u16 = 190;
/// Largest [`SgmParams::edge_cleanup_radius`] (pixels).
pub const EDGE_CLEANUP_RADIUS_MAX: u8 = 16;
/// Matching cost of a disparity whose right pixel lies outside the image: the saturated
/// u8, above any valid path cost, so it never wins.
pub(crate) const COST_INVALID: u8 = 255;
/// Path cost read beyond the first and last disparity (saturates like an invalid lane).
pub(crate) const PATH_SENTINEL: u8 = 255;

/// Semi-global matching settings. Shared settings (range, threads, uniqueness, left-right
/// and speckle filters) are the [`crate::MatcherParams`] fields.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct SgmParams {
    /// Penalty of a 1-px disparity change between neighbours along a path (census bits).
    pub p1: u16,
    /// Penalty of a larger change (census bits, > `p1`, at most [`P2_MAX`]).
    pub p2: u16,
    /// P2 adapted to the left image: along each path P2 falls with the intensity step
    /// ΔI (grey levels) from the pixel's predecessor, P2(ΔI) = P1 + (P2 − P1)·γ/(γ + ΔI)
    /// (Hirschmüller's P2'/ΔI, softened), so a disparity jump costs less across an image
    /// edge; this is γ in grey levels, 0 = constant P2 (as StereoSGBM).
    pub p2_gamma: u16,
    /// Path set.
    pub paths: SgmPaths,
    /// Census window width (odd); `width * height - 1 <= 64`.
    pub census_width: usize,
    /// Census window height (odd).
    pub census_height: usize,
    /// Rows of context above and below each band (threads, memory strips, distributed
    /// hosts), so that the vertical paths start settled: 64 keeps under 0.32 % of pixels
    /// more than 1 px from the one-band map up to 8 bands (48 gave 0.63 %); `docs/sgm.md`.
    pub band_overlap_rows: usize,
    /// Weight of the x-Sobel gradient difference (capped at the shared `prefilter_cap`)
    /// added to the census cost, in sixteenths (0 = census only).
    pub gradient_weight: u8,
    /// 3x3 median of the map before the speckle filter (as OpenCV StereoSGBM).
    pub median_filter: bool,
    /// Reject a pixel whose search range is cut by the image's left edge and whose
    /// winner is the last disparity left: its match most likely lies outside the image.
    /// (Rejecting every cut pixel, as StereoSGBM does, lost more right pixels than wrong
    /// ones on the ground truth.)
    pub reject_cut_range: bool,
    /// Depth edges aligned to intensity edges (see `docs/sgm.md`): at a disparity jump of
    /// more than 2 px between row neighbours, the strongest grey-level step within this
    /// many foreground pixels of the jump is taken as the true edge when it is stronger
    /// than `edge_cleanup_step` and than the step at the jump; the foreground pixels
    /// between it and the jump (leaked by the census window) become invalid. 0 = off.
    pub edge_cleanup_radius: u8,
    /// Smallest grey-level step that counts as an intensity edge for
    /// `edge_cleanup_radius`.
    pub edge_cleanup_step: u8,
    /// Upper bound of the cost volume per band in bytes (8 paths: 3 bytes per pixel and
    /// disparity, overlap rows included); taller images are cut into more bands (0 = no
    /// bound). A bound below the overlap's own rows gives one-row bands.
    pub max_volume_bytes: usize,
}

impl Default for SgmParams {
    fn default() -> Self {
        Self {
            p1: 24,
            p2: 120,
            p2_gamma: 8,
            paths: SgmPaths::Paths8,
            census_width: 9,
            census_height: 7,
            band_overlap_rows: 64,
            gradient_weight: 4,
            median_filter: true,
            reject_cut_range: true,
            edge_cleanup_radius: 0,
            edge_cleanup_step: 8,
            max_volume_bytes: 256 << 20,
        }
    }
}

impl SgmParams {
    /// Checks every field on its own.
    pub fn validate(&self) -> Result<(), MatchError> {
        let err = |name: &'static str, value: String, allowed: &str| MatchError::Param {
            name,
            value,
            allowed: allowed.to_string(),
        };
        if self.p1 == 0 || self.p2 <= self.p1 || self.p2 > P2_MAX {
            return Err(err(
                "p1/p2",
                format!("{}/{}", self.p1, self.p2),
                "1 <= p1 < p2 <= 190 (census bits)",
            ));
        }
        let (cw, ch) = (self.census_width, self.census_height);
        if cw % 2 == 0 || ch % 2 == 0 || cw < 3 || ch < 3 || cw * ch - 1 > CENSUS_BITS_MAX {
            return Err(err(
                "census window",
                format!("{cw}x{ch}"),
                "odd width and height >= 3 with width*height - 1 <= 64 (e.g. 9x7, 7x7, 5x5)",
            ));
        }
        if self.edge_cleanup_radius > EDGE_CLEANUP_RADIUS_MAX {
            return Err(err(
                "edge_cleanup_radius",
                self.edge_cleanup_radius.to_string(),
                "0..=16 pixels (0 = off)",
            ));
        }
        if self.band_overlap_rows > 4096 {
            return Err(err(
                "band_overlap_rows",
                self.band_overlap_rows.to_string(),
                "0..=4096",
            ));
        }
        Ok(())
    }

    /// P2 by intensity step: entry ΔI is P2(ΔI) (see [`SgmParams::p2_gamma`]), rounded,
    /// never below P1 + 1.
    pub(crate) fn p2_by_step(&self) -> [u8; 256] {
        let (p1, p2, g) = (
            f64::from(self.p1),
            f64::from(self.p2),
            f64::from(self.p2_gamma),
        );
        std::array::from_fn(|step| {
            let v = if self.p2_gamma == 0 {
                p2
            } else {
                (p1 + (p2 - p1) * g / (g + step as f64))
                    .round()
                    .max(p1 + 1.0)
            };
            v.min(p2) as u8
        })
    }

    /// Census window half sizes (x, y).
    pub fn census_radius(&self) -> (usize, usize) {
        (self.census_width / 2, self.census_height / 2)
    }
}

/// Disparity lanes per pixel: the range rounded up to 32, or to 64 for AVX-512 when that
/// costs nothing more (80 disparities run as 96 lanes of AVX2 registers rather than 128 of
/// AVX-512). Lanes past the range cost 255 like the sentinels, and a saturated lane never
/// changes a valid one, so every padding gives the same map.
pub(crate) fn padded_lanes(disparity_range: usize, simd: crate::Simd) -> usize {
    let by32 = disparity_range.div_ceil(32) * 32;
    let by64 = disparity_range.div_ceil(64) * 64;
    if simd == crate::Simd::Avx512 && by64 == by32 {
        by64
    } else {
        by32
    }
}
