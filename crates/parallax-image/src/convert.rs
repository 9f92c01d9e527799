//! Conversions the commands need between the image types and files: a disparity map read
//! by its extension, and grey shown as RGB.

use std::path::Path;

use crate::{read_disparity_png16, read_pfm, GrayImage, Image, ImageError, RgbImage};

/// A disparity map by file extension: PFM (px, non-finite = none) or 16-bit KITTI PNG
/// (d·256, 0 = none).
pub fn read_disparity(path: &Path) -> Result<Image<f32>, ImageError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("pfm") => read_pfm(path),
        Some("png") => read_disparity_png16(path),
        _ => Err(ImageError::DisparityFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// The grey image as RGB (each channel the grey value).
pub fn gray_to_rgb(gray: &GrayImage) -> RgbImage {
    let mut rgb = RgbImage::new(gray.width(), gray.height(), [0, 0, 0]);
    for (dst, &g) in rgb.data.chunks_exact_mut(3).zip(gray.data()) {
        dst.fill(g);
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grey_becomes_equal_channels_and_unknown_extensions_are_refused() {
        let mut g = GrayImage::new(2, 1, 7);
        g.set(1, 0, 200);
        assert_eq!(gray_to_rgb(&g).data, vec![7, 7, 7, 200, 200, 200]);
        let e = read_disparity(Path::new("d.tiff")).unwrap_err().to_string();
        assert!(e.contains("d.tiff") && e.contains(".pfm or .png"), "{e}");
    }
}
