use std::path::PathBuf;

/// Everything that can go wrong reading or writing an image; each variant names the file.
///
/// A variant either keeps its cause as the [`source`](std::error::Error::source) (and its
/// own message leaves it out) or prints it in its message (and has no source), so a chain
/// printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// Opening, reading or writing the file failed; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The `image` crate could not decode the file. Its message is kept as text, not as a
    /// source: `image`'s errors print their own cause and return it as their source too, so
    /// a chain would show it twice.
    #[error("{path}: cannot decode image: {message}")]
    Decode { path: PathBuf, message: String },
    /// The `image` crate could not encode the file (message kept as text, as for `Decode`).
    #[error("{path}: cannot encode image: {message}")]
    Encode { path: PathBuf, message: String },
    #[error("{path}: bad PFM: {message}")]
    Pfm { path: PathBuf, message: String },
    #[error("image buffer of {len} values does not match {width}x{height}")]
    BufferSize {
        width: usize,
        height: usize,
        len: usize,
    },
    #[error("{path}: expected a 16-bit single-channel PNG, found {found}")]
    NotPng16 { path: PathBuf, found: String },
    #[error(
        "{path}: 16-bit image whose largest value is {max}: keeping its top 8 bits would leave \
         {levels} grey levels (no texture to match); scale it to 8 bits first (its data look \
         like {bits}-bit: multiply by 2^{shift})"
    )]
    LowRange16 {
        path: PathBuf,
        max: u16,
        levels: u16,
        bits: u32,
        shift: u32,
    },
    #[error("{path}: expected a disparity map ending in .pfm or .png (16-bit KITTI)")]
    DisparityFormat { path: PathBuf },
    #[error("decimation factor {0} is not supported (use 1, 2 or 4)")]
    DecimationFactor(usize),
    /// A size that is not `COLUMNSxROWS` ([`ImageSize::parse`](crate::ImageSize::parse)).
    /// The message also names the benchmark's other size forms, as `--sizes` accepts them.
    #[error("size {text:?} is not COLUMNSxROWS (e.g. 320x240), /FACTOR (a power of two, e.g. /2) or `native`")]
    Size { text: String },
    #[error("image of {width}x{height} is too small to decimate by {factor}")]
    TooSmall {
        width: usize,
        height: usize,
        factor: usize,
    },
}
