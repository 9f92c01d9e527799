//! The one image-size type of Parallax ([`ImageSize`]) and the `AxB` pair parser shared by
//! every `WIDTHxHEIGHT`-style argument ([`parse_pair_x`]).

use std::str::FromStr;

use crate::ImageError;

/// An image size in pixels. Serialized as `{"width": .., "height": ..}`; printed and
/// parsed as `COLUMNSxROWS` (e.g. `320x240`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct ImageSize {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

impl ImageSize {
    pub fn new(width: usize, height: usize) -> Self {
        Self { width, height }
    }

    /// Number of pixels (N_col · N_row).
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Parses `COLUMNSxROWS`; both must be positive.
    pub fn parse(text: &str) -> Result<Self, ImageError> {
        match parse_pair_x::<usize>(text) {
            Some((width, height)) if width > 0 && height > 0 => Ok(Self { width, height }),
            _ => Err(ImageError::Size {
                text: text.to_string(),
            }),
        }
    }

    /// The power-of-two decimation factor that turns `self` into `target`, if there is one
    /// (the paper made 160x120 and 80x60 from 320x240 by decimation).
    pub fn decimation_factor_to(&self, target: ImageSize) -> Option<usize> {
        let mut factor = 1;
        while self.width / factor >= target.width && self.height / factor >= target.height {
            if self.width / factor == target.width && self.height / factor == target.height {
                return Some(factor);
            }
            factor *= 2;
        }
        None
    }
}

impl std::fmt::Display for ImageSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// Splits `AxB` at its first `x` or `X`; the halves are returned as written (untrimmed),
/// for callers whose messages quote them.
pub fn split_pair_x(text: &str) -> Option<(&str, &str)> {
    text.split_once(['x', 'X'])
}

/// Parses `AxB` (e.g. `320x240`, `8 X 10`): split at the first `x` or `X`, each half
/// trimmed and parsed as `T`. `None` when there is no separator or a half does not parse.
pub fn parse_pair_x<T: FromStr>(text: &str) -> Option<(T, T)> {
    let (a, b) = split_pair_x(text)?;
    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_sizes() {
        let s = ImageSize::parse("320x240").unwrap();
        assert_eq!((s.width, s.height), (320, 240));
        assert_eq!(s.to_string(), "320x240");
        assert_eq!(s.pixels(), 76_800);
        assert_eq!(
            ImageSize::parse(" 64 X 48 ").unwrap(),
            ImageSize::new(64, 48)
        );
        for bad in ["320", "0x240", "320x0", "ax240", "320x240x2", "-1x2", ""] {
            let err = ImageSize::parse(bad).unwrap_err().to_string();
            assert!(err.contains(&format!("{bad:?}")), "{err}");
        }
    }

    #[test]
    fn serializes_as_width_and_height() {
        let json = serde_json::to_string(&ImageSize::new(640, 480)).unwrap();
        assert_eq!(json, r#"{"width":640,"height":480}"#);
        let back: ImageSize = serde_json::from_str(&json).unwrap();
        assert_eq!(back, ImageSize::new(640, 480));
    }

    #[test]
    fn decimation_factor_is_a_power_of_two() {
        let base = ImageSize::new(640, 480);
        assert_eq!(base.decimation_factor_to(ImageSize::new(640, 480)), Some(1));
        assert_eq!(base.decimation_factor_to(ImageSize::new(80, 60)), Some(8));
        assert_eq!(base.decimation_factor_to(ImageSize::new(300, 200)), None);
        assert_eq!(base.decimation_factor_to(ImageSize::new(1280, 960)), None);
        // Odd sizes round down, as decimation drops the trailing column.
        assert_eq!(
            ImageSize::new(641, 481).decimation_factor_to(ImageSize::new(320, 240)),
            Some(2)
        );
    }

    #[test]
    fn pair_parser_splits_on_either_x_and_trims() {
        assert_eq!(parse_pair_x::<f32>("8x10"), Some((8.0, 10.0)));
        assert_eq!(parse_pair_x::<f32>(" 2.5 X 4 "), Some((2.5, 4.0)));
        assert_eq!(parse_pair_x::<usize>("8"), None);
        assert_eq!(parse_pair_x::<usize>("8x"), None);
        assert_eq!(parse_pair_x::<usize>("8x1x2"), None);
        assert_eq!(split_pair_x("8x 10"), Some(("8", " 10")));
    }
}
