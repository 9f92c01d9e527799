//! Typed errors of the matcher: bad parameters and bad inputs.

/// Errors for bad parameters or inputs.
///
/// No variant has a source (`ThreadPool` keeps rayon's message as text), so a chain printer
/// shows every cause once.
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
    /// The worker thread pool could not be built. Rayon's message is kept as text, not as a
    /// source: a `ThreadPoolBuildError` prints its I/O error and returns it as its source
    /// too, so a chain printer would show it twice.
    #[error("cannot build a pool of {threads} matcher threads: {message}")]
    ThreadPool { threads: usize, message: String },
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn thread_pool_cause_is_printed_once() {
        let e = MatchError::ThreadPool {
            threads: 4,
            message: "Resource temporarily unavailable (os error 11)".into(),
        };
        assert_eq!(
            e.to_string(),
            "cannot build a pool of 4 matcher threads: Resource temporarily unavailable (os error 11)"
        );
        assert!(e.source().is_none());
    }
}
