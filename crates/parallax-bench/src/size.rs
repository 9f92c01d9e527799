//! Image sizes as the benchmark and the fidelity study name them: `COLUMNSxROWS` (e.g.
//! `320x240`), `/FACTOR` (a power-of-two decimation of the input, e.g. `/2`) or `native`.

use crate::BenchError;

/// The image size type is `parallax-image`'s (one type for the whole workspace).
pub use parallax_image::ImageSize;

/// A size request: an explicit size, a decimation factor, or the input's own size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeSpec {
    /// The input pair's own size.
    Native,
    /// An explicit size, made by decimating the input.
    Fixed(ImageSize),
    /// The input decimated by this factor (a power of two; `/1` is the input itself).
    Factor(usize),
}

impl std::fmt::Display for SizeSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Native => f.write_str("native"),
            Self::Fixed(size) => size.fmt(f),
            Self::Factor(k) => write!(f, "/{k}"),
        }
    }
}

impl SizeSpec {
    /// Parses `native`, `/FACTOR` (a power of two) or `COLUMNSxROWS`.
    pub fn parse(text: &str) -> Result<Self, BenchError> {
        let t = text.trim();
        if t.eq_ignore_ascii_case("native") {
            Ok(Self::Native)
        } else if let Some(factor) = t.strip_prefix('/') {
            match factor.trim().parse::<usize>() {
                Ok(k) if k.is_power_of_two() => Ok(Self::Factor(k)),
                _ => Err(BenchError::Size(parallax_image::ImageError::Size {
                    text: text.to_string(),
                })),
            }
        } else {
            ImageSize::parse(text)
                .map(Self::Fixed)
                .map_err(BenchError::Size)
        }
    }

    /// The power-of-two decimation factor that makes this size from an `input`-sized image,
    /// if there is one (`native` is 1, `/K` is K while the input has K columns and rows).
    pub fn decimation_factor_from(&self, input: ImageSize) -> Option<usize> {
        match *self {
            Self::Native => Some(1),
            Self::Fixed(size) => input.decimation_factor_to(size),
            Self::Factor(k) => (input.width / k > 0 && input.height / k > 0).then_some(k),
        }
    }

    /// Parses a comma-separated list such as `640x480,320x240`.
    pub fn parse_list(text: &str) -> Result<Vec<Self>, BenchError> {
        text.split(',')
            .filter(|s| !s.trim().is_empty())
            .map(Self::parse)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_size_requests() {
        // (ImageSize itself is tested in parallax-image.)
        assert_eq!(
            SizeSpec::parse("320x240").unwrap(),
            SizeSpec::Fixed(ImageSize::new(320, 240))
        );
        assert!(SizeSpec::parse("ax240").is_err());
        assert_eq!(SizeSpec::parse("NATIVE").unwrap(), SizeSpec::Native);
        assert_eq!(SizeSpec::parse_list("640x480, 80x60").unwrap().len(), 2);
        assert_eq!(SizeSpec::parse(" /4").unwrap(), SizeSpec::Factor(4));
        for bad in ["/3", "/0", "/", "/x"] {
            let err = SizeSpec::parse(bad).unwrap_err().to_string();
            assert!(err.contains(&format!("{bad:?}")), "{err}");
        }
        for text in ["native", "/2", "320x240"] {
            assert_eq!(SizeSpec::parse(text).unwrap().to_string(), text);
        }
        let input = ImageSize::new(640, 480);
        assert_eq!(SizeSpec::Factor(4).decimation_factor_from(input), Some(4));
        // Decimating past one pixel leaves no image.
        assert_eq!(SizeSpec::Factor(1024).decimation_factor_from(input), None);
        assert_eq!(SizeSpec::Native.decimation_factor_from(input), Some(1));
        let fixed = SizeSpec::parse("160x120").unwrap();
        assert_eq!(fixed.decimation_factor_from(input), Some(4));
        assert_eq!(
            SizeSpec::parse("300x200")
                .unwrap()
                .decimation_factor_from(input),
            None
        );
    }
}
