//! Loading images as grey (luminance) and the 16-bit KITTI disparity PNG.

use std::path::Path;

use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, Rgb};

use crate::error::ImageError;
use crate::image::{GrayImage, Image};

/// An interleaved 8-bit RGB image (for overlays and colour maps).
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    pub width: usize,
    pub height: usize,
    /// `width * height * 3` bytes, row-major, RGB.
    pub data: Vec<u8>,
}

impl RgbImage {
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&fill);
        }
        Self {
            width,
            height,
            data,
        }
    }
    pub fn put(&mut self, x: usize, y: usize, rgb: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = (y * self.width + x) * 3;
            self.data[i..i + 3].copy_from_slice(&rgb);
        }
    }
    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.width + x) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

fn open(path: &Path) -> Result<DynamicImage, ImageError> {
    open_with_format(path).map(|(image, _)| image)
}

/// The decoded image and the format its bytes were recognised as.
fn open_with_format(path: &Path) -> Result<(DynamicImage, Option<ImageFormat>), ImageError> {
    if !path.exists() {
        return Err(ImageError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "file not found"),
        });
    }
    let reader = image::ImageReader::open(path)
        .map_err(|e| ImageError::Io {
            path: path.to_path_buf(),
            source: e,
        })?
        .with_guessed_format()
        .map_err(|e| ImageError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
    let format = reader.format();
    let image = reader.decode().map_err(|e| ImageError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok((image, format))
}

/// Rec. 601 luma weights in OpenCV's 14-bit fixed point (`cvtColor(…, COLOR_RGB2GRAY)`),
/// for colour formats other than PNG.
const LUMA_R: u32 = 4899;
const LUMA_G: u32 = 9617;
const LUMA_B: u32 = 1868;
const LUMA_SHIFT: u32 = 14;

/// Grey level of one RGB pixel, Rec. 601, rounded as OpenCV does.
pub fn luma_601(r: u8, g: u8, b: u8) -> u8 {
    let sum = LUMA_R * u32::from(r) + LUMA_G * u32::from(g) + LUMA_B * u32::from(b);
    ((sum + (1 << (LUMA_SHIFT - 1))) >> LUMA_SHIFT) as u8
}

/// libpng's `png_set_rgb_to_gray(…, 0.299, 0.587)` weights in 15-bit fixed point, as
/// OpenCV's `imread(…, IMREAD_GRAYSCALE)` asks libpng to convert a colour PNG
/// (29900 · 2^15 / 10^5 truncated, the same for green, blue the rest; no rounding).
const PNG_GREY_R: u32 = 9797;
const PNG_GREY_G: u32 = 19234;
const PNG_GREY_B: u32 = (1 << PNG_GREY_SHIFT) - PNG_GREY_R - PNG_GREY_G;
const PNG_GREY_SHIFT: u32 = 15;

/// Grey level of one RGB pixel of a colour PNG, exactly as OpenCV's `imread` in grey
/// mode gives it (libpng's conversion; it differs from `cvtColor` by one level on
/// about half the pixels of a photograph).
pub fn luma_png(r: u8, g: u8, b: u8) -> u8 {
    let sum = PNG_GREY_R * u32::from(r) + PNG_GREY_G * u32::from(g) + PNG_GREY_B * u32::from(b);
    (sum >> PNG_GREY_SHIFT) as u8
}

/// Fewest grey levels a 16-bit image must keep in 8 bits to be worth matching.
const MIN_LEVELS_FROM_16_BIT: u16 = 16;

/// Loads any supported image (PNG, PGM/PPM, JPEG; 8 or 16 bit; grey or colour) as
/// 8-bit grey. A colour PNG becomes exactly the grey image OpenCV's
/// `imread(…, IMREAD_GRAYSCALE)` gives (libpng's conversion, [`luma_png`]; 16-bit channels
/// keep their top 8 bits first); other colour formats become Rec. 601 luminance rounded
/// as `cvtColor` ([`luma_601`]; `imread` may differ there, e.g. libjpeg's own conversion);
/// 16-bit grey images keep their top 8 bits (v >> 8, as `imread`), and one whose data
/// would keep fewer than 16 levels (10- or 12-bit sensor data stored in 16 bits) is an
/// error that says how to scale it, not a textureless image.
pub fn load_gray(path: impl AsRef<Path>) -> Result<GrayImage, ImageError> {
    let path = path.as_ref();
    let (image, format) = open_with_format(path)?;
    gray_of(path, image, format)
}

/// [`load_gray`] on encoded bytes in memory (a PNG or JPEG from a message, say); `name`
/// stands for the file in the errors.
pub fn decode_gray(name: &Path, bytes: &[u8]) -> Result<GrayImage, ImageError> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| ImageError::Io {
            path: name.to_path_buf(),
            source: e,
        })?;
    let format = reader.format();
    let image = reader.decode().map_err(|e| ImageError::Decode {
        path: name.to_path_buf(),
        message: e.to_string(),
    })?;
    gray_of(name, image, format)
}

/// The grey image of a decoded one, converted as [`load_gray`] says.
fn gray_of(
    path: &Path,
    image: DynamicImage,
    format: Option<ImageFormat>,
) -> Result<GrayImage, ImageError> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if let image::DynamicImage::ImageLuma16(luma) = &image {
        let max = luma.as_raw().iter().copied().max().unwrap_or(0);
        let levels = (max >> 8) + 1;
        if max > 0 && levels < MIN_LEVELS_FROM_16_BIT {
            let bits = 16 - max.leading_zeros();
            return Err(ImageError::LowRange16 {
                path: path.to_path_buf(),
                max,
                levels,
                bits,
                shift: 16 - bits,
            });
        }
        // OpenCV's imread(IMREAD_GRAYSCALE) keeps the top 8 bits (v >> 8)
        let grey = luma.as_raw().iter().map(|&v| (v >> 8) as u8).collect();
        return Image::from_vec(w, h, grey);
    }
    if image.color().has_color() && format == Some(ImageFormat::Png) {
        // libpng strips 16-bit channels to their top byte before converting
        let rgb: Vec<[u8; 3]> = match image {
            DynamicImage::ImageRgb16(_) | DynamicImage::ImageRgba16(_) => image
                .into_rgb16()
                .as_raw()
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]].map(|v| (v >> 8) as u8))
                .collect(),
            _ => image
                .into_rgb8()
                .as_raw()
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
        };
        let grey = rgb.iter().map(|p| luma_png(p[0], p[1], p[2])).collect();
        return Image::from_vec(w, h, grey);
    }
    if image.color().has_color() {
        let rgb = image.into_rgb8();
        let grey = rgb
            .as_raw()
            .chunks_exact(3)
            .map(|p| luma_601(p[0], p[1], p[2]))
            .collect();
        return Image::from_vec(w, h, grey);
    }
    Image::from_vec(w, h, image.into_luma8().into_raw())
}

/// Loads an image as 16-bit grey (8-bit sources are scaled by 257).
pub fn load_gray_u16(path: impl AsRef<Path>) -> Result<Image<u16>, ImageError> {
    let path = path.as_ref();
    let luma = open(path)?.into_luma16();
    let (w, h) = (luma.width() as usize, luma.height() as usize);
    Image::from_vec(w, h, luma.into_raw())
}

/// Loads an image as 8-bit RGB (grey sources are replicated).
pub fn load_rgb(path: impl AsRef<Path>) -> Result<RgbImage, ImageError> {
    let rgb = open(path.as_ref())?.into_rgb8();
    Ok(RgbImage {
        width: rgb.width() as usize,
        height: rgb.height() as usize,
        data: rgb.into_raw(),
    })
}

fn encode_err(path: &Path, e: impl std::fmt::Display) -> ImageError {
    ImageError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Saves an 8-bit grey PNG.
pub fn save_gray_png(path: impl AsRef<Path>, image: &GrayImage) -> Result<(), ImageError> {
    let path = path.as_ref();
    let buf: ImageBuffer<Luma<u8>, Vec<u8>> = ImageBuffer::from_raw(
        image.width() as u32,
        image.height() as u32,
        image.data().to_vec(),
    )
    .ok_or_else(|| encode_err(path, "buffer size mismatch"))?;
    save_png(path, &buf)
}

/// Encodes `buf` as PNG in memory, then writes it atomically (`crate::atomic`).
fn save_png<P>(path: &Path, buf: &ImageBuffer<P, Vec<P::Subpixel>>) -> Result<(), ImageError>
where
    P: image::Pixel + image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
{
    let mut bytes = std::io::Cursor::new(Vec::new());
    buf.write_to(&mut bytes, ImageFormat::Png)
        .map_err(|e| encode_err(path, e))?;
    crate::atomic::write_file_atomically(path, bytes.get_ref()).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Saves an 8-bit RGB PNG.
pub fn save_rgb_png(path: impl AsRef<Path>, image: &RgbImage) -> Result<(), ImageError> {
    let path = path.as_ref();
    let buf: ImageBuffer<Rgb<u8>, Vec<u8>> =
        ImageBuffer::from_raw(image.width as u32, image.height as u32, image.data.clone())
            .ok_or_else(|| encode_err(path, "buffer size mismatch"))?;
    save_png(path, &buf)
}

/// Writes a disparity map as a KITTI 16-bit PNG: value = round(d * 256), 0 = no value.
/// Disparities that are invalid, negative or beyond 255.99 px are written as 0.
pub fn write_disparity_png16(
    path: impl AsRef<Path>,
    disparity: &Image<f32>,
) -> Result<(), ImageError> {
    let path = path.as_ref();
    let raw: Vec<u16> = disparity
        .data()
        .iter()
        .map(|&d| {
            if d.is_finite() && d > 0.0 {
                (d * 256.0).round().clamp(1.0, 65535.0) as u16
            } else {
                0
            }
        })
        .collect();
    let buf: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(disparity.width() as u32, disparity.height() as u32, raw)
            .ok_or_else(|| encode_err(path, "buffer size mismatch"))?;
    save_png(path, &buf)
}

/// Writes a depth map (metres, non-finite = none) as a ROS `16UC1` depth image: a 16-bit
/// grey PNG of millimetres, 0 = no value. Depths beyond 65.535 m do not fit and are
/// written as 0 too; returns how many there were.
pub fn write_depth_png16_mm(
    path: impl AsRef<Path>,
    depth_m: &Image<f32>,
) -> Result<usize, ImageError> {
    let path = path.as_ref();
    let mut beyond = 0usize;
    let raw: Vec<u16> = depth_m
        .data()
        .iter()
        .map(|&z| {
            let mm = (f64::from(z) * 1000.0).round();
            if !(z.is_finite() && mm >= 1.0) {
                0
            } else if mm > f64::from(u16::MAX) {
                beyond += 1;
                0
            } else {
                mm as u16
            }
        })
        .collect();
    let buf: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(depth_m.width() as u32, depth_m.height() as u32, raw)
            .ok_or_else(|| encode_err(path, "buffer size mismatch"))?;
    save_png(path, &buf)?;
    Ok(beyond)
}

/// Reads a KITTI 16-bit disparity PNG (d = value / 256; 0 becomes invalid).
pub fn read_disparity_png16(path: impl AsRef<Path>) -> Result<Image<f32>, ImageError> {
    let path = path.as_ref();
    let img = open(path)?;
    let found = format!("{:?}", img.color());
    let DynamicImage::ImageLuma16(buf) = img else {
        return Err(ImageError::NotPng16 {
            path: path.to_path_buf(),
            found,
        });
    };
    let (w, h) = (buf.width() as usize, buf.height() as usize);
    let data = buf
        .into_raw()
        .into_iter()
        .map(|v| {
            if v == 0 {
                f32::INFINITY
            } else {
                f32::from(v) / 256.0
            }
        })
        .collect();
    Image::from_vec(w, h, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png16_round_trip_is_exact_for_1_256_steps() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.png");
        let img = Image::from_fn(7, 4, |x, y| {
            if (x + y) % 3 == 0 {
                f32::INFINITY
            } else {
                (x * 37 + y * 11) as f32 / 256.0 + 1.0
            }
        });
        write_disparity_png16(&path, &img).unwrap();
        let back = read_disparity_png16(&path).unwrap();
        for (a, b) in img.data().iter().zip(back.data()) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn missing_and_truncated_files_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope.png");
        let err = load_gray(&missing).unwrap_err();
        // The file is the message, the OS error its source: a chain prints each once.
        assert_eq!(err.to_string(), missing.display().to_string());
        let cause = std::error::Error::source(&err).map(ToString::to_string);
        assert_eq!(cause.as_deref(), Some("file not found"));
        let p = dir.path().join("t.png");
        let img = GrayImage::new(16, 16, 7);
        save_gray_png(&p, &img).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        assert!(load_gray(&p).is_err());
    }

    fn save_u16(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u16) {
        let buf: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_fn(w, h, |x, y| Luma([f(x, y)]));
        buf.save(path).unwrap();
    }

    /// Full-range 16-bit data keep their top 8 bits; 12-bit data stored in 16 bits would
    /// keep 16 levels at most, so it is an error that says how to scale.
    #[test]
    fn sixteen_bit_images_keep_the_top_bits_or_are_refused_when_that_leaves_no_texture() {
        let dir = tempfile::tempdir().unwrap();
        let full = dir.path().join("full.png");
        save_u16(&full, 8, 4, |x, y| (x * 8000 + y * 300) as u16);
        let g = load_gray(&full).unwrap();
        // as cv2.imread(IMREAD_GRAYSCALE): 56900 -> 222, 383 -> 1
        assert_eq!(g.get(7, 3), ((7 * 8000 + 3 * 300) >> 8) as u8);
        assert_eq!(g.get(7, 3), 222);
        let twelve = dir.path().join("twelve.png");
        save_u16(&twelve, 8, 4, |x, y| (x * 500 + y * 7) as u16);
        let e = load_gray(&twelve).unwrap_err().to_string();
        assert!(
            e.contains("twelve.png") && e.contains("12-bit") && e.contains("2^4"),
            "{e}"
        );
        // an all-zero 16-bit image is just black (no error)
        let black = dir.path().join("black.png");
        save_u16(&black, 4, 4, |_, _| 0);
        assert!(load_gray(&black).unwrap().data().iter().all(|&v| v == 0));
    }

    #[test]
    fn colour_becomes_rec601_luma_as_opencv() {
        // OpenCV: cvtColor of (R, G, B) = (200, 100, 50) gives 124; pure channels 76 / 150 / 29.
        assert_eq!(luma_601(200, 100, 50), 124);
        assert_eq!(luma_601(255, 0, 0), 76);
        assert_eq!(luma_601(0, 255, 0), 150);
        assert_eq!(luma_601(0, 0, 255), 29);
        assert_eq!(luma_601(255, 255, 255), 255);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.png");
        let rgb = RgbImage {
            width: 2,
            height: 1,
            data: vec![200, 100, 50, 0, 255, 0],
        };
        save_rgb_png(&p, &rgb).unwrap();
        // a PNG goes through libpng's conversion, as OpenCV's imread in grey mode:
        // pure green is 149 there (19234 * 255 >> 15), 150 with cvtColor
        assert_eq!(luma_png(0, 255, 0), 149);
        assert_eq!(luma_png(255, 255, 255), 255);
        assert_eq!(luma_png(200, 100, 50), 124);
        assert_eq!(load_gray(&p).unwrap().data(), &[124, 149]);
        // other formats: cvtColor's rounding
        let ppm = dir.path().join("c.ppm");
        image::RgbImage::from_raw(2, 1, rgb.data.clone())
            .unwrap()
            .save(&ppm)
            .unwrap();
        assert_eq!(load_gray(&ppm).unwrap().data(), &[124, 150]);
    }

    #[test]
    fn grey_png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.png");
        let img = Image::from_fn(9, 5, |x, y| (x * 20 + y) as u8);
        save_gray_png(&p, &img).unwrap();
        assert_eq!(load_gray(&p).unwrap(), img);
    }
}

#[cfg(test)]
mod format_tests {
    use super::*;

    /// TIFF and BMP load as PNG does (issue #19: "The image format Tiff is not supported").
    #[test]
    fn tiff_and_bmp_load_like_png() {
        let dir = std::env::temp_dir().join(format!("parallax-formats-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let grey = image::GrayImage::from_fn(37, 21, |x, y| image::Luma([(x * 7 + y * 11) as u8]));
        let mut loaded = Vec::new();
        for ext in ["png", "tif", "bmp"] {
            let path = dir.join(format!("g.{ext}"));
            grey.save(&path).unwrap();
            loaded.push(load_gray(&path).unwrap());
        }
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(loaded[0].data(), loaded[1].data());
        assert_eq!(loaded[0].data(), loaded[2].data());
        assert_eq!(loaded[0].data(), grey.as_raw().as_slice());
    }
}
