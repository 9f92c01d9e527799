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
}

impl SpeckleScratch {
    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.visited.capacity() + 4 * (self.stack.capacity() + self.region.capacity())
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

#[cfg(test)]
mod tests {
    use super::*;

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
