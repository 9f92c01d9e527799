//! `parallax-matcher` owns disparity: the SVS / Konolige-style block matcher
//! (prefilter → SAD with running box sums → winner-take-all → 1/8-pixel
//! sub-pixel → texture, uniqueness, left-right and speckle filters) and the semi-global
//! matcher ([`SemiGlobalMatcher`], `sgm/`: census + gradient cost → 8 or 5 paths →
//! winner-take-all → the same codes and filters), both behind [`Matcher`] and one API,
//! [`DisparityMatcher`].
//!
//! API: [`MatcherParams`], [`Matcher::new`] (or [`BlockMatcher::new`],
//! [`SemiGlobalMatcher::new`]), then [`DisparityMatcher`]: `compute` / `compute_into`,
//! `compute_rows` (for the block matcher bit-identical to the same rows of a full frame,
//! before the region-global [`filter_speckles`]), `compute_rows_speckled` (with the speckle
//! regions inside the rows filtered; [`filter_speckles_seams`] finishes a map pasted from such
//! bands), `compute_fixed` (i16, 1/8 px: the [`codes`]); [`MatcherParams::input_rows`],
//! [`split_rows`] (the row bands of the threads, five-path SGM's aside, and of the
//! distributed engine),
//! [`MatchError`]. Output: disparity of the left image in pixels, invalid = `+inf`.
//!
//! Files import downwards only: `algorithm` → `api`; `matcher` → `band` → {`kernel` → `kernel::{x86, portable}`
//! → `kernel::scalar` → `kernel::scratch`; `post`; `edges` → `texture`; `prefilter`}, and
//! `matcher` → {`speckle`, `split`}; at the bottom `geometry`, `simd`, `codes`,
//! `params` → `error`.

mod algorithm;
mod api;
mod band;
pub mod codes;
mod edges;
mod error;
mod geometry;
mod kernel;
mod matcher;
mod params;
mod post;
mod prefilter;
mod sgm;
mod simd;
mod speckle;
mod split;
mod texture;

pub use algorithm::Matcher;
pub use api::DisparityMatcher;
pub use edges::{EDGE_JUMP_PX, RUN_GAP};
pub use error::MatchError;
pub use matcher::BlockMatcher;
pub use params::{
    Algorithm, LrCheck, MatcherParams, Prefilter, SgmParams, SgmPaths, Subpixel, DISPARITY_ABS_MAX,
    PREFILTER_CAP_MAX, PREFILTER_SIZE_MAX, PREFILTER_SIZE_MIN, SGM_MAPPING_UNIQUENESS_RATIO,
    SGM_UNIQUENESS_RATIO, THREADS_MAX, WINDOW_MAX, WINDOW_MIN,
};
pub use post::subpixel_offset_eighths;
pub use sgm::params::{CENSUS_BITS_MAX, EDGE_CLEANUP_RADIUS_MAX, P2_MAX};
pub use sgm::SemiGlobalMatcher;
pub use simd::Simd;
pub use speckle::{filter_speckles, filter_speckles_seams, filter_speckles_with, SpeckleScratch};
pub use split::{row_band, split_rows};
