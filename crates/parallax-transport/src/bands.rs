//! Splitting a frame into row bands and finishing a merged map.
//!
//! The split is the matcher's own ([`parallax_matcher::split_rows`], re-exported here), the
//! one its threads use (but for five-path semi-global matching, whose threads cut by work). The matcher guarantees that `BlockMatcher::compute_rows_speckled`
//! over any rows is bit-identical to the same rows of a full-frame run except for the speckle
//! regions that reach the band's edges: host 1 merges the bands and then runs
//! [`finish_merged`], which settles those regions across the seams, so the merged map equals
//! `BlockMatcher::compute`'s.

use parallax_image::Image;
use parallax_matcher::{MatcherParams, SpeckleScratch};

pub use parallax_matcher::split_rows;

/// Finishes a map merged from bands computed with `BlockMatcher::compute_rows_speckled`:
/// the speckle regions that reach a seam (`band_starts`: the first row of each band) are
/// settled over the whole map. Serial, but it only floods regions from the seam rows, each
/// fill bounded by the speckle size.
pub fn finish_merged(
    params: &MatcherParams,
    merged: &mut Image<f32>,
    band_starts: &[usize],
    scratch: &mut SpeckleScratch,
) {
    let (size, range) = (params.speckle_size, params.speckle_range_px);
    parallax_matcher::filter_speckles_seams(merged, size, range, band_starts, scratch);
}
