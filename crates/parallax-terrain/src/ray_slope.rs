//! The height error that range error makes on sloping ground.
//!
//! A disparity error moves a point along its own viewing ray (see `uncertainty`): by
//! σ_h vertically and, from the camera at (0, 0, H), by σ_horiz = σ_h · d/(H − z)
//! horizontally, radially (d the point's horizontal distance from the camera). On flat
//! ground only the vertical part changes a cell's mean height; where the ground slopes
//! along the ray by g (m/m), the horizontal part adds g·σ_horiz: the flank of a rock,
//! shifted towards the camera, raises the cells in front of it. Far from the camera
//! rays are grazing (d/(H − z) ≈ 3-5 at 4-7 m for a 1.44 m camera), so this is the
//! larger error on any real slope. A cell's σ becomes
//!
//! ```text
//! σ' = σ · √(1 + (g_r · d / (H − z))²)
//! ```
//!
//! with g_r the slope of the cell means along the ray (central differences of the
//! neighbouring cells' means, less their own noise: g_r² is estimated without bias as
//! the squared difference quotient minus its variance, floored at 0). The top of a
//! dome and open ground keep their σ; the flanks, where a shifted rock shows, get theirs
//! widened.

use crate::binning::CellAccum;
use crate::GridGeometry;

/// Widens each known cell's `sigma` (m, raster order, NaN = unknown) by the slope of
/// the cell means along the ray from a camera `camera_height_m` above the origin.
pub(crate) fn widen_for_range_error(
    sigma: &mut [f32],
    cells: &[CellAccum],
    geometry: &GridGeometry,
    min_points: u32,
    camera_height_m: f32,
    factor: &mut Vec<f32>,
) {
    let (cols, rows, cell) = (geometry.cols, geometry.rows, f64::from(geometry.cell_m));
    let known = |i: usize| {
        let c = &cells[i];
        (c.n >= min_points && sigma[i].is_finite())
            .then(|| (c.sums[2] / f64::from(c.n), f64::from(sigma[i])))
    };
    // Slope of the means and its variance along one axis from the neighbours at
    // `a` (− side) and `b` (+ side), either possibly missing.
    let diff = |a: Option<(f64, f64)>, b: Option<(f64, f64)>, mid: (f64, f64)| match (a, b) {
        (Some(a), Some(b)) => Some((
            (b.0 - a.0) / (2.0 * cell),
            (a.1 * a.1 + b.1 * b.1) / (4.0 * cell * cell),
        )),
        (Some(a), None) => Some((
            (mid.0 - a.0) / cell,
            (a.1 * a.1 + mid.1 * mid.1) / (cell * cell),
        )),
        (None, Some(b)) => Some((
            (b.0 - mid.0) / cell,
            (b.1 * b.1 + mid.1 * mid.1) / (cell * cell),
        )),
        (None, None) => None,
    };
    factor.clear();
    factor.resize(sigma.len(), 1.0);
    for row in 0..rows {
        for col in 0..cols {
            let i = row * cols + col;
            let Some(mid) = known(i) else { continue };
            let at = |c: Option<usize>, r: Option<usize>| match (c, r) {
                (Some(c), Some(r)) if c < cols && r < rows => known(r * cols + c),
                _ => None,
            };
            // x grows with the column; y falls with the row.
            let gx = diff(
                at(col.checked_sub(1), Some(row)),
                at(Some(col + 1), Some(row)),
                mid,
            );
            let gy = diff(
                at(Some(col), Some(row + 1)),
                at(Some(col), row.checked_sub(1)),
                mid,
            );
            let (x, y) = geometry.cell_centre(col, row);
            let (x, y) = (f64::from(x), f64::from(y));
            let d = x.hypot(y);
            let lever = f64::from(camera_height_m) - mid.0;
            if d <= 0.0 || lever <= 0.0 {
                continue;
            }
            let (ux, uy) = (x / d, y / d);
            let (gx, vx) = gx.unwrap_or((0.0, 0.0));
            let (gy, vy) = gy.unwrap_or((0.0, 0.0));
            let g = gx * ux + gy * uy;
            let g2 = (g * g - (vx * ux * ux + vy * uy * uy)).max(0.0);
            let f = g2 * (d / lever).powi(2);
            factor[i] = (1.0 + f).sqrt() as f32;
        }
    }
    for (s, f) in sigma.iter_mut().zip(factor.iter()) {
        *s *= f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 9 × 9 grid of 0.125 m cells centred at (x0, y0), heights `h(x, y)`, 8 points a
    /// cell, and σ `sigma` everywhere.
    fn grid(x0: f32, y0: f32, h: impl Fn(f32, f32) -> f32) -> (GridGeometry, Vec<CellAccum>) {
        let g = GridGeometry::new(0.125, 9, 9, x0 - 9.0 * 0.0625, y0 - 9.0 * 0.0625).unwrap();
        let mut cells = vec![CellAccum::EMPTY; g.len()];
        for row in 0..g.rows {
            for col in 0..g.cols {
                let (x, y) = g.cell_centre(col, row);
                for _ in 0..8 {
                    cells[row * g.cols + col].add(0.0, 0.0, h(x, y));
                }
            }
        }
        (g, cells)
    }

    fn widened(x0: f32, y0: f32, h: impl Fn(f32, f32) -> f32, sigma: f32) -> Vec<f32> {
        let (g, cells) = grid(x0, y0, h);
        let mut s = vec![sigma; g.len()];
        widen_for_range_error(&mut s, &cells, &g, 3, 1.44, &mut Vec::new());
        s
    }

    #[test]
    fn flat_ground_and_slopes_across_the_ray_keep_their_sigma() {
        for s in widened(0.0, 4.0, |_, _| 0.1, 0.02) {
            assert_eq!(s, 0.02);
        }
        // Straight ahead the ray runs along y: a slope along x does not count.
        let centre = 4 * 9 + 4;
        let s = widened(0.0, 4.0, |x, _| 0.5 * x, 0.02);
        assert!((s[centre] - 0.02).abs() < 1e-6, "{}", s[centre]);
    }

    #[test]
    fn a_slope_along_the_ray_widens_sigma_by_the_lever() {
        // z = 0.5·(y − 4) around y = 4 m: g = 0.5, less the central difference's own
        // variance 2σ²/(2c)²; lever d/(H − z) = 4/1.44.
        let (sigma, c) = (0.02f64, 0.125f64);
        let s = widened(0.0, 4.0, |_, y| 0.5 * (y - 4.0), sigma as f32);
        let g2 = 0.25 - 2.0 * sigma * sigma / (4.0 * c * c);
        let expect = sigma * (1.0 + g2 * (4.0f64 / 1.44).powi(2)).sqrt();
        let got = f64::from(s[4 * 9 + 4]);
        assert!((got - expect).abs() < 1e-4, "{got} vs {expect}");
        // Farther away the rays are more grazing: the same slope widens more.
        let far = widened(0.0, 7.0, |_, y| 0.5 * (y - 7.0), sigma as f32);
        assert!(far[4 * 9 + 4] > s[4 * 9 + 4] * 1.5);
        // Unknown cells stay unknown.
        let (g, cells) = grid(0.0, 4.0, |_, _| 0.0);
        let mut nan = vec![f32::NAN; g.len()];
        widen_for_range_error(&mut nan, &cells, &g, 3, 1.44, &mut Vec::new());
        assert!(nan.iter().all(|s| s.is_nan()));
    }
}
