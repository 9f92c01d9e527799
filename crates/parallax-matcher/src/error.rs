//! Typed errors of the matcher: bad parameters and bad inputs.

/// Errors for bad parameters or inputs.
#[derive(Debug, thiserror::Error)]
pub enum MatchError {
    /// Left and right images differ in size.
    #[error("left image is {lw}x{lh} but right image is {rw}x{rh}")]
    SizeMismatch {
        lw: usize,
        lh: usize,
        rw: usize,
        rh: usize,
    },
    /// A parameter outside its allowed set.
    #[error("invalid parameter {name} = {value}: {allowed}")]
    Param {
        name: &'static str,
        value: String,
        allowed: String,
    },
    /// The parameters do not fit this image (window or range larger than the image).
    #[error("image {width}x{height} too small: {reason}")]
    ImageTooSmall {
        width: usize,
        height: usize,
        reason: String,
    },
    /// `compute_rows` asked for rows outside the image.
    #[error("rows {start}..{end} are outside the image height {height}")]
    Rows {
        start: usize,
        end: usize,
        height: usize,
    },
    /// The worker thread pool could not be built; rayon's error is the source.
    #[error("cannot build a pool of {threads} matcher threads")]
    ThreadPool {
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}
