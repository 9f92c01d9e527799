//! Prefilters (LoG, OpenCV normalised response, OpenCV x-Sobel): each maps a grey
//! row neighbourhood to a u8 in `0..=2*cap` (`cap` = zero response), written into a
//! row padded on both sides with copies of its edge values.
//!
//! Every output row depends only on source rows near it, so computing any subset of
//! rows gives the same values as a full-frame run.

use parallax_image::GrayImage;

use crate::params::Prefilter;
use crate::simd::{Simd, StagePath};

/// Log2 of the LoG output gain: response (in 1/256 grey levels) >> this.
const LOG_SHIFT: u32 = 5;
/// 5-tap binomial kernel, sum 16, sigma = 1 px.
const BINOMIAL5: [i32; 5] = [1, 4, 6, 4, 1];
/// Fixed-point shift of the OpenCV normalised-response arithmetic.
const NORM_SHIFT: u32 = 10;

/// Per-call scratch for the prefilters (vertical sums of one row).
#[derive(Default)]
pub(crate) struct PrefilterScratch {
    vsum: Vec<i32>,
    smooth: Vec<i32>,
}

impl PrefilterScratch {
    pub(crate) fn bytes(&self) -> usize {
        (self.vsum.capacity() + self.smooth.capacity()) * 4
    }
}

fn clamp_row(y: isize, h: usize) -> usize {
    y.clamp(0, h as isize - 1) as usize
}

fn reflect101(y: isize, h: usize) -> usize {
    if h == 1 {
        return 0;
    }
    let hi = h as isize - 1;
    let y = if y < 0 { -y } else { y };
    let y = if y > hi { 2 * hi - y } else { y };
    y.clamp(0, hi) as usize
}

#[inline]
fn cap_value(v: i32, cap: i32) -> u8 {
    (v.clamp(-cap, cap) + cap) as u8
}

/// What to compute: prefilter kind, its window and cap, and the row padding.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrefilterSpec {
    pub kind: Prefilter,
    pub size: usize,
    pub cap: u8,
    pub pad: usize,
    /// The matcher's instruction-set choice ([`Simd::stage_path`]).
    pub simd: Simd,
}

/// Writes prefiltered row `y` of `src` into `out` (`pad + width + pad` bytes).
pub(crate) fn prefilter_row(
    spec: &PrefilterSpec,
    src: &GrayImage,
    y: usize,
    out: &mut [u8],
    scratch: &mut PrefilterScratch,
) {
    #[cfg(target_arch = "x86_64")]
    if spec.simd.stage_path() == StagePath::Avx2 {
        // SAFETY: `stage_path` gives Avx2 only where the CPU has AVX2.
        unsafe { prefilter_row_avx2(spec, src, y, out, scratch) };
        return;
    }
    prefilter_row_body(spec, src, y, out, scratch);
}

/// [`prefilter_row`] compiled for AVX2 (the same code, vectorised 16 x-Sobel or 8
/// normalised / LoG pixels wide).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn prefilter_row_avx2(
    spec: &PrefilterSpec,
    src: &GrayImage,
    y: usize,
    out: &mut [u8],
    scratch: &mut PrefilterScratch,
) {
    prefilter_row_body(spec, src, y, out, scratch);
}

#[inline(always)]
fn prefilter_row_body(
    spec: &PrefilterSpec,
    src: &GrayImage,
    y: usize,
    out: &mut [u8],
    scratch: &mut PrefilterScratch,
) {
    let (kind, size, pad) = (spec.kind, spec.size, spec.pad);
    let w = src.width();
    let cap = i32::from(spec.cap);
    let body = &mut out[pad..pad + w];
    match kind {
        Prefilter::Xsobel => xsobel_row(src, y, cap, body),
        Prefilter::Normalized => normalized_row(src, y, size, cap, body, scratch),
        Prefilter::Log => log_row(src, y, cap, body, scratch),
    }
    let (first, last) = (out[pad], out[pad + w - 1]);
    out[..pad].fill(first);
    out[pad + w..].fill(last);
}

/// OpenCV `prefilterXSobel`: rows reflected (101), first and last column zero response.
/// In i16 (|response| <= 4 * 255), so it vectorises 16 pixels wide with AVX2.
#[inline(always)]
fn xsobel_row(src: &GrayImage, y: usize, cap: i32, out: &mut [u8]) {
    let (w, h) = (src.width(), src.height());
    let r0 = src.row(reflect101(y as isize - 1, h));
    let r1 = src.row(y);
    let r2 = src.row(reflect101(y as isize + 1, h));
    let zero = cap as u8;
    out[0] = zero;
    out[w - 1] = zero;
    let n = w.saturating_sub(2);
    if n == 0 {
        return;
    }
    // interior pixels x = 1..w - 1: right neighbours from 2, left ones from 0
    let (a0, b0) = (&r0[2..][..n], &r0[..n]);
    let (a1, b1) = (&r1[2..][..n], &r1[..n]);
    let (a2, b2) = (&r2[2..][..n], &r2[..n]);
    let body = &mut out[1..][..n];
    let cap = cap as i16;
    for i in 0..n {
        let d0 = i16::from(a0[i]) - i16::from(b0[i]);
        let d1 = i16::from(a1[i]) - i16::from(b1[i]);
        let d2 = i16::from(a2[i]) - i16::from(b2[i]);
        body[i] = ((d0 + 2 * d1 + d2).clamp(-cap, cap) + cap) as u8;
    }
}

/// OpenCV `prefilterNorm`: (4c + 4-neighbours) * g - box(size) * s, >> 10, replicate borders.
#[inline(always)]
fn normalized_row(
    src: &GrayImage,
    y: usize,
    size: usize,
    cap: i32,
    out: &mut [u8],
    scratch: &mut PrefilterScratch,
) {
    let (w, h) = (src.width(), src.height());
    let half = (size / 2) as isize;
    let mut scale_g = (size * size / 8) as i32;
    let scale_s = (1024 + scale_g) / (scale_g * 2);
    scale_g *= scale_s;
    let vsum = &mut scratch.vsum;
    vsum.clear();
    vsum.resize(w, 0);
    for dy in -half..=half {
        let row = src.row(clamp_row(y as isize + dy, h));
        for (v, &p) in vsum.iter_mut().zip(row) {
            *v += i32::from(p);
        }
    }
    let prev = src.row(clamp_row(y as isize - 1, h));
    let curr = src.row(y);
    let next = src.row(clamp_row(y as isize + 1, h));
    let at = |x: isize| vsum[x.clamp(0, w as isize - 1) as usize];
    let mut sum: i32 = (-half..=half).map(at).sum();
    for x in 0..w {
        if x > 0 {
            sum += at(x as isize + half) - at(x as isize - half - 1);
        }
        let xl = x.saturating_sub(1);
        let xr = (x + 1).min(w - 1);
        let cross = i32::from(curr[x]) * 4
            + i32::from(curr[xl])
            + i32::from(curr[xr])
            + i32::from(prev[x])
            + i32::from(next[x]);
        let val = (cross * scale_g - sum * scale_s) >> NORM_SHIFT;
        out[x] = cap_value(val, cap);
    }
}

/// LoG: binomial 5x5 smoothing (x256), 4-neighbour Laplacian, >> LOG_SHIFT, capped.
#[inline(always)]
fn log_row(src: &GrayImage, y: usize, cap: i32, out: &mut [u8], scratch: &mut PrefilterScratch) {
    let (w, h) = (src.width(), src.height());
    // smooth[k * w + x] holds the smoothed rows y-1, y, y+1 (k = 0, 1, 2).
    let smooth = &mut scratch.smooth;
    smooth.clear();
    smooth.resize(3 * w, 0);
    let vsum = &mut scratch.vsum;
    for k in 0..3 {
        let yc = y as isize + k as isize - 1;
        vsum.clear();
        vsum.resize(w, 0);
        for (t, &wt) in BINOMIAL5.iter().enumerate() {
            let row = src.row(clamp_row(clamp_row(yc, h) as isize + t as isize - 2, h));
            for (v, &p) in vsum.iter_mut().zip(row) {
                *v += wt * i32::from(p);
            }
        }
        let dst = &mut smooth[k * w..(k + 1) * w];
        for (x, d) in dst.iter_mut().enumerate() {
            let mut s = 0;
            for (t, &wt) in BINOMIAL5.iter().enumerate() {
                let xx = (x as isize + t as isize - 2).clamp(0, w as isize - 1) as usize;
                s += wt * vsum[xx];
            }
            *d = s;
        }
    }
    let (up, mid, down) = (&smooth[..w], &smooth[w..2 * w], &smooth[2 * w..]);
    for x in 0..w {
        let xl = x.saturating_sub(1);
        let xr = (x + 1).min(w - 1);
        let lap = 4 * mid[x] - mid[xl] - mid[xr] - up[x] - down[x];
        out[x] = cap_value(lap >> LOG_SHIFT, cap);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(kind: Prefilter, img: &GrayImage, y: usize) -> Vec<u8> {
        let pad = 3;
        let mut out = vec![0u8; img.width() + 2 * pad];
        let mut s = PrefilterScratch::default();
        let spec = PrefilterSpec {
            kind,
            size: 9,
            cap: 31,
            pad,
            simd: Simd::detect(),
        };
        prefilter_row(&spec, img, y, &mut out, &mut s);
        out
    }

    #[test]
    fn flat_image_gives_a_constant_near_zero_response() {
        let img = GrayImage::new(20, 12, 77);
        for kind in [Prefilter::Xsobel, Prefilter::Log] {
            let out = run(kind, &img, 5);
            assert!(out.iter().all(|&v| v == 31), "{kind:?}: {out:?}");
        }
        // OpenCV's integer scales of the normalised response do not cancel exactly:
        // (8 * 510 - 81 * 51) * 77 >> 10 = -4 for a 9x9 window.
        let out = run(Prefilter::Normalized, &img, 5);
        assert!(out.iter().all(|&v| v == 27), "{out:?}");
    }

    /// Random grey image (xorshift), with runs of 0 and 255 for the extreme responses.
    fn random_image(w: usize, h: usize, seed: u64) -> GrayImage {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        GrayImage::from_fn(w, h, |_, _| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            match state % 8 {
                0 => 0,
                1 => 255,
                _ => (state >> 24) as u8,
            }
        })
    }

    /// OpenCV's x-Sobel per pixel in i32, as the reference.
    fn xsobel_reference(src: &GrayImage, y: usize, cap: i32) -> Vec<u8> {
        let (w, h) = (src.width(), src.height());
        let rows = [y as isize - 1, y as isize, y as isize + 1].map(|r| src.row(reflect101(r, h)));
        (0..w)
            .map(|x| {
                if x == 0 || x + 1 == w {
                    return cap as u8;
                }
                let v: i32 = rows
                    .iter()
                    .zip([1, 2, 1])
                    .map(|(r, k)| k * (i32::from(r[x + 1]) - i32::from(r[x - 1])))
                    .sum();
                cap_value(v, cap)
            })
            .collect()
    }

    /// The dispatched prefilters (AVX2 where the CPU has it) equal the baseline-compiled
    /// code, and the x-Sobel the per-pixel i32 reference, on random images of many
    /// widths, every row, several caps and windows.
    #[test]
    fn prefilters_equal_their_references_on_random_images() {
        let mut scratch = PrefilterScratch::default();
        for (i, w) in (1..70).chain([127, 128, 129, 333]).enumerate() {
            let h = 1 + i % 7;
            let img = random_image(w, h, i as u64 + 1);
            for kind in [Prefilter::Xsobel, Prefilter::Normalized, Prefilter::Log] {
                for (cap, size) in [(1u8, 5usize), (31, 9), (63, 21)] {
                    let spec = |simd| PrefilterSpec {
                        kind,
                        size,
                        cap,
                        pad: 2,
                        simd,
                    };
                    for y in 0..h {
                        let mut got = vec![0u8; w + 4];
                        let mut scalar = vec![0u8; w + 4];
                        let mut want = vec![0u8; w + 4];
                        prefilter_row(&spec(Simd::detect()), &img, y, &mut got, &mut scratch);
                        prefilter_row(&spec(Simd::Scalar), &img, y, &mut scalar, &mut scratch);
                        prefilter_row_body(&spec(Simd::Scalar), &img, y, &mut want, &mut scratch);
                        let at = format!("{kind:?} w {w} h {h} y {y} cap {cap}");
                        assert_eq!(got, want, "{at}");
                        assert_eq!(scalar, want, "{at} (scalar choice)");
                        if kind == Prefilter::Xsobel {
                            assert_eq!(
                                got[2..w + 2],
                                xsobel_reference(&img, y, cap.into()),
                                "{at}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn xsobel_ramp_is_positive_and_capped() {
        let img = GrayImage::from_fn(16, 8, |x, _| (x * 3) as u8);
        let out = run(Prefilter::Xsobel, &img, 4);
        // interior: d = 6 per row, weights 1+2+1 -> 24
        assert_eq!(out[3 + 5], 31 + 24);
        let steep = GrayImage::from_fn(16, 8, |x, _| (x * 15) as u8);
        assert_eq!(run(Prefilter::Xsobel, &steep, 4)[3 + 5], 62);
        // padding replicates the (zero-response) edge column
        assert_eq!(out[0], out[3]);
    }

    #[test]
    fn log_responds_to_a_bright_dot_with_a_dip_around_it() {
        let img = GrayImage::from_fn(15, 15, |x, y| if x == 7 && y == 7 { 255 } else { 0 });
        let out = run(Prefilter::Log, &img, 7);
        assert!(out[3 + 7] > 31, "centre {}", out[3 + 7]);
        assert!(out[3 + 9] < 31, "ring {}", out[3 + 9]);
    }
}
