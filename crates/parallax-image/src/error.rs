use std::path::PathBuf;

/// Everything that can go wrong reading or writing an image; each variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: cannot decode image: {message}")]
    Decode { path: PathBuf, message: String },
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
    #[error("decimation factor {0} is not supported (use 1, 2 or 4)")]
    DecimationFactor(usize),
    #[error("image of {width}x{height} is too small to decimate by {factor}")]
    TooSmall {
        width: usize,
        height: usize,
        factor: usize,
    },
}
