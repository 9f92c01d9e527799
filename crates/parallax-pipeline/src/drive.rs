//! The grid of a fused map over a whole drive: the single-frame extent (`width_m` across,
//! `depth_m` ahead) grown by how far the poses move from the first, in the first frame's
//! ground frame.

use parallax_geometry::{ground_from_ground, RobotPose};
use parallax_terrain::{GridGeometry, TerrainError, TerrainParams};

/// The drive's grid for `poses` (the first pose's ground frame), cells of `params.cell_m`.
pub fn drive_grid(
    params: &TerrainParams,
    poses: &[RobotPose],
) -> Result<GridGeometry, TerrainError> {
    let (width_m, depth_m) = (params.width_m, params.depth_m);
    let cell = params.cell_m;
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (0f64, 0f64, 0f64, 0f64);
    if let Some(first) = poses.first() {
        for p in poses {
            let t = ground_from_ground(first, p).translation_m();
            x_lo = x_lo.min(t[0]);
            x_hi = x_hi.max(t[0]);
            y_lo = y_lo.min(t[1]);
            y_hi = y_hi.max(t[1]);
        }
    }
    let side = x_hi.max(-x_lo);
    let x_min = -f64::from(width_m) / 2.0 - side;
    let y_min = y_lo.min(0.0);
    let cols = ((f64::from(width_m) + 2.0 * side) / f64::from(cell)).ceil() as usize;
    let rows = ((y_hi + f64::from(depth_m) - y_min) / f64::from(cell)).ceil() as usize;
    GridGeometry::new(cell, cols, rows, x_min as f32, y_min as f32)
}

/// The grid of a live fused map, whose poses are not known ahead: the single-frame extent
/// grown by `radius_m` every way (the robot may drive that far from its first pose).
pub fn live_grid(params: &TerrainParams, radius_m: f64) -> Result<GridGeometry, TerrainError> {
    let (width_m, depth_m, cell) = (
        f64::from(params.width_m),
        f64::from(params.depth_m),
        f64::from(params.cell_m),
    );
    let r = if radius_m.is_finite() {
        radius_m.max(0.0)
    } else {
        0.0
    };
    let cols = ((width_m + 2.0 * r) / cell).ceil() as usize;
    let rows = ((depth_m + 2.0 * r) / cell).ceil() as usize;
    GridGeometry::new(
        params.cell_m,
        cols,
        rows,
        (-width_m / 2.0 - r) as f32,
        (-r) as f32,
    )
}
