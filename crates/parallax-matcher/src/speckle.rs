//! Speckle filter (OpenCV `filterSpeckles` semantics): 4-connected regions whose
//! neighbouring disparities differ by at most `max_diff` px, of at most `max_size`
//! pixels, become invalid. Region-global, so it runs on whole (merged) frames.

use parallax_image::{Image, INVALID_DISPARITY};

/// Buffers of the speckle filter, kept between frames.
#[derive(Default)]
pub struct SpeckleScratch {
    visited: Vec<bool>,
    stack: Vec<u32>,
    region: Vec<u32>,
    /// Fixed-point frame with a one-pixel invalid border (matcher path).
    framed: Vec<i16>,
}

impl SpeckleScratch {
    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.visited.capacity()
            + 4 * (self.stack.capacity() + self.region.capacity())
            + 2 * self.framed.capacity()
    }
}

/// Removes small regions of similar disparity (they become [`INVALID_DISPARITY`]).
/// Allocates its buffers; use [`filter_speckles_with`] to reuse them.
pub fn filter_speckles(disparity: &mut Image<f32>, max_size: usize, max_diff: f32) {
    filter_speckles_with(
        disparity,
        max_size,
        max_diff,
        &mut SpeckleScratch::default(),
    );
}

/// [`filter_speckles`] with caller-kept buffers.
pub fn filter_speckles_with(
    disparity: &mut Image<f32>,
    max_size: usize,
    max_diff: f32,
    scratch: &mut SpeckleScratch,
) {
    if max_size == 0 {
        return;
    }
    let (w, h) = (disparity.width(), disparity.height());
    let data = disparity.data_mut();
    let visited = &mut scratch.visited;
    visited.clear();
    visited.resize(w * h, false);
    for start in 0..w * h {
        if visited[start] || !data[start].is_finite() {
            continue;
        }
        scratch.stack.clear();
        scratch.region.clear();
        visited[start] = true;
        scratch.stack.push(start as u32);
        while let Some(p) = scratch.stack.pop() {
            scratch.region.push(p);
            let p = p as usize;
            let v = data[p];
            let (x, y) = (p % w, p / w);
            let mut visit = |q: usize| {
                if !visited[q] && data[q].is_finite() && (data[q] - v).abs() <= max_diff {
                    visited[q] = true;
                    scratch.stack.push(q as u32);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
        }
        if scratch.region.len() <= max_size {
            for &p in &scratch.region {
                data[p as usize] = INVALID_DISPARITY;
            }
        }
    }
}

/// The matcher's path: [`filter_speckles_with`] on the 1/8-px fixed-point frame
/// `fixed` (`width` x `height`, invalid = `invalid`), written as pixels into `out`.
/// Same result as converting first and filtering the f32 image: values are exact
/// multiples of 1/8 px, so |a - b| <= max_diff (f32) is |a8 - b8| <= floor(8 max_diff).
/// A one-pixel invalid border replaces the bounds tests and the index division.
#[allow(clippy::too_many_arguments)]
pub(crate) fn filter_speckles_fixed(
    fixed: &[i16],
    width: usize,
    height: usize,
    invalid: i16,
    max_size: usize,
    max_diff_px: f32,
    scratch: &mut SpeckleScratch,
    out: &mut [f32],
) {
    let (w, h) = (width, height);
    let fw = w + 2;
    let framed = &mut scratch.framed;
    framed.clear();
    framed.resize(fw * (h + 2), invalid);
    for y in 0..h {
        framed[(y + 1) * fw + 1..][..w].copy_from_slice(&fixed[y * w..(y + 1) * w]);
    }
    if max_size > 0 {
        let scale = f64::from(crate::post::SUBPIXEL_SCALE);
        let thr = (f64::from(max_diff_px) * scale)
            .floor()
            .min(f64::from(1u32 << 20)) as i32;
        let bufs = (
            &mut scratch.visited,
            &mut scratch.stack,
            &mut scratch.region,
        );
        label_framed(framed, fw, invalid, max_size, thr, bufs);
    }
    let inv_scale = 1.0 / crate::post::SUBPIXEL_SCALE as f32;
    for y in 0..h {
        let src = &framed[(y + 1) * fw + 1..][..w];
        for (o, &v) in out[y * w..(y + 1) * w].iter_mut().zip(src) {
            *o = if v == invalid {
                INVALID_DISPARITY
            } else {
                f32::from(v) * inv_scale
            };
        }
    }
}

/// Visited flags, flood-fill stack and region list.
type FillBuffers<'a> = (&'a mut Vec<bool>, &'a mut Vec<u32>, &'a mut Vec<u32>);

/// Flood fill of every region of the framed buffer; small ones become `invalid`.
fn label_framed(
    framed: &mut [i16],
    fw: usize,
    invalid: i16,
    max_size: usize,
    thr: i32,
    (visited, stack, region): FillBuffers<'_>,
) {
    let n = framed.len();
    // invalid pixels (the border included) never join a region: mark them visited
    visited.clear();
    visited.extend(framed.iter().map(|&v| v == invalid));
    for start in fw..n - fw {
        if visited[start] {
            continue;
        }
        stack.clear();
        region.clear();
        visited[start] = true;
        stack.push(start as u32);
        let mut count = 0usize;
        while let Some(p) = stack.pop() {
            count += 1;
            if count <= max_size {
                region.push(p);
            }
            let p = p as usize;
            let v = i32::from(framed[p]);
            for q in [p - 1, p + 1, p - fw, p + fw] {
                if !visited[q] && (i32::from(framed[q]) - v).abs() <= thr {
                    visited[q] = true;
                    stack.push(q as u32);
                }
            }
        }
        if count <= max_size {
            for &p in region.iter() {
                framed[p as usize] = invalid;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-point path equals converting to pixels and filtering the f32 image.
    #[test]
    fn fixed_path_equals_float_filter() {
        let (w, h) = (37usize, 23usize);
        let mut s = 0x1234_5678_9abc_def1u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for case in 0..40 {
            let spread = [3u64, 12, 40, 200][case % 4];
            let fixed: Vec<i16> = (0..w * h)
                .map(|_| {
                    let r = next();
                    if r % 5 == 0 {
                        i16::MIN
                    } else {
                        (r / 5 % spread) as i16 - 8
                    }
                })
                .collect();
            let (size, diff) = (
                [0usize, 1, 4, 30][case % 4],
                [0.0f32, 0.125, 0.3, 1.0, 2.0][case % 5],
            );
            let mut float = Image::from_fn(w, h, |x, y| {
                let v = fixed[y * w + x];
                if v == i16::MIN {
                    INVALID_DISPARITY
                } else {
                    f32::from(v) / 8.0
                }
            });
            filter_speckles(&mut float, size, diff);
            let mut out = vec![0.0f32; w * h];
            let mut scratch = SpeckleScratch::default();
            filter_speckles_fixed(&fixed, w, h, i16::MIN, size, diff, &mut scratch, &mut out);
            let same = out
                .iter()
                .zip(float.data())
                .all(|(a, b)| a == b || (!a.is_finite() && !b.is_finite()));
            assert!(same, "case {case}: size {size} diff {diff}");
        }
    }

    #[test]
    fn small_island_is_removed_and_large_plane_kept() {
        let mut d = Image::from_fn(20, 10, |x, y| {
            if (3..5).contains(&x) && (3..5).contains(&y) {
                40.0
            } else {
                10.0 + 0.1 * x as f32
            }
        });
        filter_speckles(&mut d, 4, 1.0);
        assert!(!d.get(3, 3).is_finite() && !d.get(4, 4).is_finite());
        assert_eq!(d.get(10, 5), 11.0);
        // a region of 5 pixels survives max_size 4
        let mut e = Image::from_fn(20, 10, |x, y| if y == 0 && x < 5 { 40.0 } else { 10.0 });
        filter_speckles(&mut e, 4, 1.0);
        assert_eq!(e.get(2, 0), 40.0);
    }

    #[test]
    fn invalid_pixels_separate_regions() {
        let mut d = Image::from_fn(9, 1, |x, _| if x == 4 { f32::INFINITY } else { 5.0 });
        filter_speckles(&mut d, 4, 1.0);
        assert!(d.data().iter().all(|v| !v.is_finite()));
    }
}
