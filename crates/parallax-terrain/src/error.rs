//! The one error type of `parallax-terrain`.

use std::path::PathBuf;

use parallax_image::ImageError;

/// Everything that can go wrong building, rendering or writing a terrain map. A variant
/// either keeps its cause as the [`source`](std::error::Error::source) (and its own message
/// leaves it out) or has no source, so a chain printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// A parameter is out of its valid range.
    #[error("terrain parameter `{name}` = {value}: expected {expected}")]
    InvalidParam {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// The grid would be too large to allocate sensibly.
    #[error("terrain grid of {cols}x{rows} cells exceeds the limit of {max} cells (use larger cells or a smaller extent)")]
    GridTooLarge {
        cols: usize,
        rows: usize,
        max: usize,
    },
    /// The top-down picture would be too large to allocate sensibly.
    #[error("map.png would be {width}x{height} px, more than {max} pixels: use at most {max_px_per_cell} px per cell or larger cells")]
    ImageTooLarge {
        width: usize,
        height: usize,
        max: usize,
        max_px_per_cell: usize,
    },
    /// An organised cloud does not have one point per image pixel.
    #[error("organised cloud of {points} points does not match the {width}x{height} image")]
    CloudSize {
        points: usize,
        width: usize,
        height: usize,
    },
    /// Per-point height variances that do not match the points one to one.
    #[error("{variances} height variances for {points} points: expected one per point")]
    VarianceCount { variances: usize, points: usize },
    /// Reading or writing a raster failed.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A camera pose or ground plane the frames cannot represent.
    #[error(transparent)]
    Geometry(#[from] parallax_geometry::GeometryError),
    /// Any other file-system failure, naming the file; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Serialising `map.json` failed; serde_json's error is the source.
    #[error("{path}: cannot write JSON")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
}
