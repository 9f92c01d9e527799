use crate::error::ImageError;
use crate::image::{GrayImage, Image};

fn check_factor(width: usize, height: usize, factor: usize) -> Result<(), ImageError> {
    if !matches!(factor, 1 | 2 | 4) {
        return Err(ImageError::DecimationFactor(factor));
    }
    if width / factor == 0 || height / factor == 0 {
        return Err(ImageError::TooSmall {
            width,
            height,
            factor,
        });
    }
    Ok(())
}

/// The steps the decimators take to decimate by `factor` (a power of two): 4s, then a 2 if
/// one is left (16 = 4·4, 8 = 4·2); empty for 1. `None` unless `factor` is a power of two.
pub fn decimation_steps(factor: usize) -> Option<Vec<usize>> {
    if !factor.is_power_of_two() {
        return None;
    }
    let mut steps = Vec::new();
    let mut left = factor;
    while left > 1 {
        let step = if left.is_multiple_of(4) { 4 } else { 2 };
        steps.push(step);
        left /= step;
    }
    Some(steps)
}

/// Decimates a grey image by 1, 2 or 4 with a box average (as the paper decimated
/// 320x240 to 160x120 and 80x60). Odd trailing rows/columns are dropped.
pub fn decimate_gray(image: &GrayImage, factor: usize) -> Result<GrayImage, ImageError> {
    check_factor(image.width(), image.height(), factor)?;
    if factor == 1 {
        return Ok(image.clone());
    }
    let (w, h) = (image.width() / factor, image.height() / factor);
    let area = (factor * factor) as u32;
    Ok(Image::from_fn(w, h, |x, y| {
        let mut sum = 0u32;
        for dy in 0..factor {
            let row = image.row(y * factor + dy);
            for dx in 0..factor {
                sum += u32::from(row[x * factor + dx]);
            }
        }
        ((sum + area / 2) / area) as u8
    }))
}

/// Decimates a float map by averaging the finite values of each block; a block with
/// no finite value stays invalid. `scale` multiplies the result (disparities shrink
/// by the factor when the image does: pass `1.0 / factor`).
pub fn decimate_mean_f32(
    image: &Image<f32>,
    factor: usize,
    scale: f32,
) -> Result<Image<f32>, ImageError> {
    check_factor(image.width(), image.height(), factor)?;
    let (w, h) = (image.width() / factor, image.height() / factor);
    Ok(Image::from_fn(w, h, |x, y| {
        let (mut sum, mut n) = (0.0f32, 0u32);
        for dy in 0..factor {
            let row = image.row(y * factor + dy);
            for dx in 0..factor {
                let v = row[x * factor + dx];
                if v.is_finite() {
                    sum += v;
                    n += 1;
                }
            }
        }
        if n == 0 {
            f32::INFINITY
        } else {
            sum / n as f32 * scale
        }
    }))
}

#[cfg(test)]
mod tests {

    #[test]
    fn decimation_steps_multiply_to_the_factor() {
        assert_eq!(decimation_steps(1), Some(vec![]));
        assert_eq!(decimation_steps(8), Some(vec![4, 2]));
        assert_eq!(decimation_steps(16), Some(vec![4, 4]));
        assert_eq!(decimation_steps(6), None);
        assert_eq!(decimation_steps(0), None);
    }

    use super::*;

    #[test]
    fn decimate_by_two_averages_blocks() {
        let img = Image::from_vec(4, 2, vec![0, 2, 10, 10, 4, 6, 10, 10]).unwrap();
        let d = decimate_gray(&img, 2).unwrap();
        assert_eq!((d.width(), d.height()), (2, 1));
        assert_eq!(d.data(), &[3, 10]);
    }

    #[test]
    fn bad_factor_is_an_error() {
        let img = GrayImage::new(8, 8, 0);
        assert!(decimate_gray(&img, 3).is_err());
        assert!(decimate_gray(&GrayImage::new(1, 1, 0), 2).is_err());
    }

    #[test]
    fn float_decimation_skips_invalid() {
        let img = Image::from_vec(2, 2, vec![f32::INFINITY, 4.0, 8.0, f32::NAN]).unwrap();
        let d = decimate_mean_f32(&img, 2, 0.5).unwrap();
        assert_eq!(d.data(), &[3.0]);
    }
}
