//! The matcher's fixed-point disparity codes (SVS): i16 in 1/8 px, [`INVALID_CODE`] for an
//! invalid pixel. The matcher computes in these codes; [`crate::DisparityMatcher::compute`]
//! converts them with [`code_to_px`], and the distributed engine's wire format carries them
//! as they are.

use parallax_image::INVALID_DISPARITY;

/// Fixed-point scale of the i16 codes: 1/8 pixel, as SVS.
pub const SUBPIXEL_SCALE: i32 = 8;
/// The code of an invalid pixel.
pub const INVALID_CODE: i16 = i16::MIN;

/// The disparity of a code, in pixels ([`INVALID_DISPARITY`] for [`INVALID_CODE`]).
#[inline]
pub fn code_to_px(code: i16) -> f32 {
    if code == INVALID_CODE {
        INVALID_DISPARITY
    } else {
        f32::from(code) / SUBPIXEL_SCALE as f32
    }
}

/// The code of a disparity in pixels, truncated towards zero (saturating at the i16
/// range); any non-finite disparity is [`INVALID_CODE`]. Exact for every disparity the
/// matcher produces.
#[inline]
pub fn px_to_code(px: f32) -> i16 {
    if px.is_finite() {
        (px * SUBPIXEL_SCALE as f32) as i16
    } else {
        INVALID_CODE
    }
}

/// The code of `px` if [`code_to_px`] gives `px` back bit for bit ([`INVALID_DISPARITY`]
/// itself included), else `None` (a fraction finer than 1/8 px, out of range, -0.0, NaN,
/// -inf).
pub fn exact_code(px: f32) -> Option<i16> {
    if px.to_bits() == INVALID_DISPARITY.to_bits() {
        return Some(INVALID_CODE);
    }
    let q = px * SUBPIXEL_SCALE as f32;
    if !q.is_finite() || q.fract() != 0.0 || q <= f32::from(INVALID_CODE) || q > f32::from(i16::MAX)
    {
        return None;
    }
    let code = q as i16;
    (code_to_px(code).to_bits() == px.to_bits()).then_some(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_pixels_convert_both_ways() {
        assert_eq!(code_to_px(-28), -3.5);
        assert_eq!(
            code_to_px(INVALID_CODE).to_bits(),
            INVALID_DISPARITY.to_bits()
        );
        assert_eq!(px_to_code(-3.5), -28);
        assert_eq!(px_to_code(INVALID_DISPARITY), INVALID_CODE);
        assert_eq!(px_to_code(f32::NAN), INVALID_CODE);
        for code in [i16::MIN + 1, -1, 0, 1, 7, 8, i16::MAX] {
            assert_eq!(px_to_code(code_to_px(code)), code);
            assert_eq!(exact_code(code_to_px(code)), Some(code));
        }
    }

    #[test]
    fn negative_zero_and_out_of_range_have_no_exact_code() {
        assert_eq!(exact_code(-0.0), None);
        assert_eq!(exact_code(5000.0), None);
        assert_eq!(exact_code(0.1), None);
        assert_eq!(exact_code(-3.5), Some(-28));
        assert_eq!(exact_code(f32::NEG_INFINITY), None);
        assert_eq!(exact_code(f32::NAN), None);
        assert_eq!(exact_code(INVALID_DISPARITY), Some(INVALID_CODE));
    }
}
