//! Depth edges aligned to intensity edges: the census window (9x7) that straddles a
//! depth edge is decided by the stronger texture, usually the foreground's, so the
//! foreground disparity leaks up to a window radius across the true edge. The true edge
//! usually is an intensity edge; where the strongest grey-level step within `radius`
//! pixels on the foreground side of a disparity jump is clearly stronger than the step at
//! the jump itself, the foreground pixels between that step and the jump are taken to be
//! leaked and become invalid (never moved to another disparity).
//!
//! Row-local (reads only the row and its image row), so bands give the same result; the
//! same scalar code after every kernel's decision, so the maps stay bit-exact across them.

use crate::codes::{INVALID_CODE, SUBPIXEL_SCALE};

/// Disparity step (pixels) between two valid neighbours that counts as a depth edge
/// (strictly more; the speckle filter's 2 px range keeps smaller steps in one surface).
pub(crate) const EDGE_JUMP_PX: i32 = 2;

/// Settings of [`cleanup_row`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct EdgeCleanup {
    /// Foreground pixels searched for an intensity edge (0 = off).
    pub radius: usize,
    /// Smallest grey-level step that counts as an intensity edge (strictly more).
    pub min_step: u8,
}

/// Cleans one row of codes `row` against its left-image row `image` (same width);
/// `orig` is scratch (the row before any pixel is invalidated: jumps are found on it).
pub(crate) fn cleanup_row(c: &EdgeCleanup, row: &mut [i16], image: &[u8], orig: &mut Vec<i16>) {
    let w = row.len();
    if c.radius == 0 || w < 2 {
        return;
    }
    debug_assert_eq!(image.len(), w);
    orig.clear();
    orig.extend_from_slice(row);
    // grey-level step between pixels i and i + 1
    let step = |i: usize| image[i].abs_diff(image[i + 1]);
    let jump = EDGE_JUMP_PX * SUBPIXEL_SCALE;
    for a in 0..w - 1 {
        let b = a + 1;
        let (ca, cb) = (orig[a], orig[b]);
        if ca == INVALID_CODE || cb == INVALID_CODE || (i32::from(ca) - i32::from(cb)).abs() <= jump
        {
            continue;
        }
        let at_jump = step(a);
        // (k, step) of the strongest step k + 1 pixels into the foreground; first on ties
        let mut best: Option<(usize, u8)> = None;
        let mut consider = |k: usize, s: u8| {
            if best.is_none_or(|(_, m)| s > m) {
                best = Some((k, s));
            }
        };
        let fg_left = ca > cb;
        for k in 0..c.radius {
            if fg_left {
                // boundary between a - k - 1 and a - k
                if a < k + 1 {
                    break;
                }
                consider(k, step(a - k - 1));
            } else {
                // boundary between b + k and b + k + 1
                if b + k + 1 >= w {
                    break;
                }
                consider(k, step(b + k));
            }
        }
        if let Some((k, s)) = best {
            if s > c.min_step && s > at_jump {
                let leaked = if fg_left { a - k..=a } else { b..=b + k };
                row[leaked].fill(INVALID_CODE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: EdgeCleanup = EdgeCleanup {
        radius: 4,
        min_step: 8,
    };

    fn codes(px: &[i32]) -> Vec<i16> {
        px.iter()
            .map(|&d| {
                if d < 0 {
                    INVALID_CODE
                } else {
                    (d * SUBPIXEL_SCALE) as i16
                }
            })
            .collect()
    }

    #[test]
    fn foreground_leaked_past_an_intensity_edge_becomes_invalid() {
        // intensity edge between pixels 3 and 4; the foreground (20 px) leaks to pixel 5
        let image = [100, 100, 100, 100, 10, 10, 10, 10, 10, 10];
        let mut row = codes(&[20, 20, 20, 20, 20, 20, 5, 5, 5, 5]);
        cleanup_row(&C, &mut row, &image, &mut Vec::new());
        assert_eq!(row, codes(&[20, 20, 20, 20, -1, -1, 5, 5, 5, 5]));
        // mirrored: foreground on the right
        let image: Vec<u8> = image.iter().rev().copied().collect();
        let mut row = codes(&[5, 5, 5, 5, 20, 20, 20, 20, 20, 20]);
        cleanup_row(&C, &mut row, &image, &mut Vec::new());
        assert_eq!(row, codes(&[5, 5, 5, 5, -1, -1, 20, 20, 20, 20]));
    }

    #[test]
    fn a_jump_on_its_own_intensity_edge_a_small_step_or_off_is_left_alone() {
        let image = [100, 100, 100, 100, 10, 10, 10, 10];
        let row = codes(&[20, 20, 20, 20, 5, 5, 5, 5]);
        let mut out = row.clone();
        cleanup_row(&C, &mut out, &image, &mut Vec::new());
        assert_eq!(out, row, "jump at the edge");
        let row = codes(&[20, 20, 20, 20, 20, 20, 18, 18]);
        let mut out = row.clone();
        cleanup_row(&C, &mut out, &image, &mut Vec::new());
        assert_eq!(out, row, "2 px is no depth edge");
        let row = codes(&[20, 20, 20, 20, 20, 5, 5, 5]);
        let mut out = row.clone();
        cleanup_row(
            &EdgeCleanup { radius: 0, ..C },
            &mut out,
            &image,
            &mut Vec::new(),
        );
        assert_eq!(out, row, "radius 0 is off");
        let flat = [50u8; 8];
        let mut out = row.clone();
        cleanup_row(&C, &mut out, &flat, &mut Vec::new());
        assert_eq!(out, row, "no intensity edge");
    }
}
