//! Where the cells are: [`GridGeometry`] maps ground coordinates to cells and back.
//!
//! Cells are stored in raster order, the order of every image Parallax writes: row 0 is
//! the **far** edge (largest y), the last row the near edge (y = `y_min_m`); column 0 is
//! the left edge (x = `x_min_m`). Index = `row * cols + col`.

use crate::TerrainError;

/// Most cells a grid may have: 4 M cells (a 256 m × 256 m map at 12.5 cm). Mapping takes
/// about 300 bytes per cell (layers, integral images, outputs), so this bounds a map to
/// about 1.2 GB; a typo such as `--cell-m 0.001` is an error, not a 20 GB allocation.
pub const MAX_CELLS: usize = 4 * 1024 * 1024;

/// The geometry of a terrain grid, in the ground frame (x right, y forward, z up).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridGeometry {
    /// Cell side in metres.
    pub cell_m: f32,
    /// Number of columns (across, x).
    pub cols: usize,
    /// Number of rows (forward, y).
    pub rows: usize,
    /// x of the left edge.
    pub x_min_m: f32,
    /// y of the near edge.
    pub y_min_m: f32,
}

impl GridGeometry {
    /// A grid of `cols × rows` cells whose near-left corner is at (`x_min_m`, `y_min_m`).
    pub fn new(
        cell_m: f32,
        cols: usize,
        rows: usize,
        x_min_m: f32,
        y_min_m: f32,
    ) -> Result<Self, TerrainError> {
        if !(cell_m.is_finite() && cell_m > 0.0) {
            return Err(TerrainError::InvalidParam {
                name: "cell_m",
                value: f64::from(cell_m),
                expected: "a finite value > 0",
            });
        }
        if cols == 0 || rows == 0 || cols.saturating_mul(rows) > MAX_CELLS {
            return Err(TerrainError::GridTooLarge {
                cols,
                rows,
                max: MAX_CELLS,
            });
        }
        for (name, v) in [("x_min_m", x_min_m), ("y_min_m", y_min_m)] {
            if !v.is_finite() {
                return Err(TerrainError::InvalidParam {
                    name,
                    value: f64::from(v),
                    expected: "a finite coordinate",
                });
            }
        }
        Ok(Self {
            cell_m,
            cols,
            rows,
            x_min_m,
            y_min_m,
        })
    }

    /// `round(width/cell)` × `round(depth/cell)` cells, x centred on 0, y from 0.
    pub fn from_extent(cell_m: f32, width_m: f32, depth_m: f32) -> Result<Self, TerrainError> {
        let count = |name: &'static str, len: f32| -> Result<usize, TerrainError> {
            let n = (f64::from(len) / f64::from(cell_m)).round();
            if n.is_finite() && n >= 1.0 && n <= MAX_CELLS as f64 {
                Ok(n as usize)
            } else {
                Err(TerrainError::InvalidParam {
                    name,
                    value: f64::from(len),
                    expected: "an extent of at least one cell",
                })
            }
        };
        let cols = count("width_m", width_m)?;
        let rows = count("depth_m", depth_m)?;
        let x_min_m = -(cols as f32) * cell_m / 2.0;
        Self::new(cell_m, cols, rows, x_min_m, 0.0)
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// True when the grid has no cells (never, for a validated geometry).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// x of the right edge.
    pub fn x_max_m(&self) -> f32 {
        self.x_min_m + self.cols as f32 * self.cell_m
    }

    /// y of the far edge.
    pub fn y_max_m(&self) -> f32 {
        self.y_min_m + self.rows as f32 * self.cell_m
    }

    /// The (col, row) of the cell holding ground point (x, y), `None` outside the map
    /// or for non-finite coordinates.
    pub fn cell_of(&self, x_m: f32, y_m: f32) -> Option<(usize, usize)> {
        let inv = 1.0 / self.cell_m;
        let fx = (x_m - self.x_min_m) * inv;
        let fy = (self.y_max_m() - y_m) * inv;
        if fx >= 0.0 && fx < self.cols as f32 && fy >= 0.0 && fy < self.rows as f32 {
            Some((
                (fx as usize).min(self.cols - 1),
                (fy as usize).min(self.rows - 1),
            ))
        } else {
            None
        }
    }

    /// Index (`row * cols + col`) of the cell holding (x, y).
    pub fn index_of(&self, x_m: f32, y_m: f32) -> Option<usize> {
        self.cell_of(x_m, y_m).map(|(c, r)| r * self.cols + c)
    }

    /// Ground (x, y) of the centre of cell (col, row).
    pub fn cell_centre(&self, col: usize, row: usize) -> (f32, f32) {
        (
            self.x_min_m + (col as f32 + 0.5) * self.cell_m,
            self.y_max_m() - (row as f32 + 0.5) * self.cell_m,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_extent_is_64_by_80_cells_and_rows_run_far_to_near() {
        let g = GridGeometry::from_extent(0.125, 8.0, 10.0).unwrap();
        assert_eq!((g.cols, g.rows), (64, 80));
        assert_eq!(g.x_min_m, -4.0);
        assert_eq!(g.y_max_m(), 10.0);
        // Near-left corner is the last row, first column.
        assert_eq!(g.cell_of(-3.99, 0.01), Some((0, 79)));
        // Far-right corner is row 0, last column.
        assert_eq!(g.cell_of(3.99, 9.99), Some((63, 0)));
        assert_eq!(g.cell_of(4.01, 5.0), None);
        assert_eq!(g.cell_of(0.0, -0.01), None);
        assert_eq!(g.cell_of(f32::NAN, 1.0), None);
        let (x, y) = g.cell_centre(0, 79);
        assert!((x + 3.9375).abs() < 1e-6 && (y - 0.0625).abs() < 1e-6);
    }

    #[test]
    fn bad_geometry_is_an_error() {
        assert!(GridGeometry::from_extent(0.0, 8.0, 10.0).is_err());
        assert!(GridGeometry::from_extent(0.125, 0.01, 10.0).is_err());
        assert!(GridGeometry::new(0.1, 1 << 20, 1 << 20, 0.0, 0.0).is_err());
    }
}
