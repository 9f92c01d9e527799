//! The rock field: a height grid in the ground frame (x right, y forward, z up,
//! origin on the ground below the left camera) built from fBm ground plus rocks,
//! with the per-cell data the renderer needs (gradients, rock ids, block maxima).
//!
//! The grid *is* the terrain: the renderer casts rays against its bilinear
//! interpolation, and `heightGT.pfm` is this grid, so the ground truth is exact.

use serde::{Deserialize, Serialize};

use crate::noise::{fbm2, SplitMix64};

/// Cells per side of one block of the block-maximum acceleration grid.
pub const BLOCK_CELLS: usize = 16;
/// Largest rock footprint relative to its height (radius = height × U(min, max)).
const ROCK_RADIUS_PER_HEIGHT: (f64, f64) = (1.1, 2.0);
/// Smallest rock radius (a 5 cm rock is at least 8 cm wide).
const MIN_ROCK_RADIUS_M: f64 = 0.08;
/// Clearance kept between two rock footprints.
const ROCK_CLEARANCE_M: f64 = 0.15;
/// Wavelength of the ground's largest fBm octave.
const GROUND_WAVELENGTH_M: f64 = 2.0;
/// Ground fBm octaves (2 m down to 12.5 cm) and their gain.
const GROUND_OCTAVES: usize = 5;
const GROUND_GAIN: f32 = 0.55;
/// The ground undulation fades to zero over this distance at the grid border, so
/// the flat plane z = 0 beyond the grid joins it without a step.
const BORDER_TAPER_M: f64 = 0.5;
/// Superquadric exponent range of the rock caps (2 = half-ellipsoid, larger = boxier).
const ROCK_EXPONENT: (f64, f64) = (2.0, 3.5);

/// One rock: centre on the ground (ground frame), footprint radius, height above
/// the surrounding ground (the ground height at its centre).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rock {
    pub id: usize,
    pub x_m: f64,
    pub y_m: f64,
    pub radius_m: f64,
    pub height_m: f64,
}

/// The lattice of a height grid's samples: sample (column i, row j) lies at
/// x = x_min_m + i·cell_m, y = y_max_m − j·cell_m (row 0 is the far edge, so a PFM
/// viewer shows "forward" up). Between samples the surface is bilinear.
///
/// Samples are points (`columns` of them span (columns − 1)·cell_m), not the cells of a
/// terrain map (`parallax_terrain::GridGeometry`: `cols` areas spanning cols·cell_m, in
/// f32, from the near edge). `heightGT.json` stores these fields as they are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleGrid {
    pub x_min_m: f64,
    pub y_max_m: f64,
    pub cell_m: f64,
    pub columns: usize,
    pub rows: usize,
}

impl SampleGrid {
    pub fn x_max_m(&self) -> f64 {
        self.x_min_m + (self.columns.saturating_sub(1)) as f64 * self.cell_m
    }
    pub fn y_min_m(&self) -> f64 {
        self.y_max_m - (self.rows.saturating_sub(1)) as f64 * self.cell_m
    }
    /// Continuous (column, row) of a ground point.
    pub fn to_grid(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        (
            (x_m - self.x_min_m) / self.cell_m,
            (self.y_max_m - y_m) / self.cell_m,
        )
    }
    pub fn contains(&self, x_m: f64, y_m: f64) -> bool {
        x_m >= self.x_min_m && x_m <= self.x_max_m() && y_m >= self.y_min_m() && y_m <= self.y_max_m
    }
}

/// A true height field on a grid (metres, ground frame).
#[derive(Clone, Debug, PartialEq)]
pub struct HeightGrid {
    pub geometry: SampleGrid,
    /// `rows × columns`, row-major, heights z in metres.
    pub heights_m: Vec<f32>,
}

impl HeightGrid {
    /// Height at sample (i, j), clamped to the grid.
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f32 {
        let g = &self.geometry;
        self.heights_m[j.min(g.rows - 1) * g.columns + i.min(g.columns - 1)]
    }

    /// Bilinear height at a ground point, `None` outside the grid.
    pub fn height_at(&self, x_m: f64, y_m: f64) -> Option<f64> {
        if !self.geometry.contains(x_m, y_m) {
            return None;
        }
        let (u, v) = self.geometry.to_grid(x_m, y_m);
        Some(bilinear(
            &self.heights_m,
            self.geometry.columns,
            self.geometry.rows,
            u,
            v,
        ) as f64)
    }
}

/// Bilinear sample of a row-major grid at continuous (u, v), clamped to the border.
#[inline]
pub(crate) fn bilinear(data: &[f32], columns: usize, rows: usize, u: f64, v: f64) -> f32 {
    let u = u.clamp(0.0, (columns - 1) as f64);
    let v = v.clamp(0.0, (rows - 1) as f64);
    let (i, j) = (
        (u as usize).min(columns.saturating_sub(2)),
        (v as usize).min(rows.saturating_sub(2)),
    );
    let (tx, ty) = ((u - i as f64) as f32, (v - j as f64) as f32);
    let i1 = (i + 1).min(columns - 1);
    let j1 = (j + 1).min(rows - 1);
    let a = data[j * columns + i];
    let b = data[j * columns + i1];
    let c = data[j1 * columns + i];
    let d = data[j1 * columns + i1];
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

/// What decides the rock field (a subset of `SceneParams`).
#[derive(Clone, Debug)]
pub struct FieldParams {
    pub seed: u64,
    pub rocks: usize,
    pub rock_height_m: (f64, f64),
    pub ground_roughness_m: f64,
    pub geometry: SampleGrid,
    /// Where rocks may be placed: forward range and |x| ≤ `x_per_y` · y.
    pub rock_y_range_m: (f64, f64),
    pub rock_x_per_y: f64,
}

/// The generated field: heights plus what the renderer needs to shade it.
#[derive(Clone, Debug)]
pub struct RockField {
    pub grid: HeightGrid,
    pub rocks: Vec<Rock>,
    /// ∂z/∂x and ∂z/∂y per sample (central differences), for smooth shading normals.
    pub grad_x: Vec<f32>,
    pub grad_y: Vec<f32>,
    /// Rock index + 1 per sample (0 = bare ground), for albedo.
    pub rock_of: Vec<u16>,
    /// Maximum height per block of `BLOCK_CELLS`² cells (including the shared border).
    pub block_max: Vec<f32>,
    pub block_columns: usize,
    pub block_rows: usize,
    pub z_min_m: f64,
    pub z_max_m: f64,
}

struct RockShape {
    rock: Rock,
    base_m: f64,
    exponent: f64,
}

fn place_rocks(p: &FieldParams, ground: impl Fn(f64, f64) -> f64) -> Vec<RockShape> {
    let mut rng = SplitMix64::new(p.seed ^ 0x00C0_FFEE_0000_0001);
    let mut shapes: Vec<RockShape> = Vec::new();
    let (h_lo, h_hi) = p.rock_height_m;
    let max_tries = p.rocks * 200;
    let mut tries = 0;
    while shapes.len() < p.rocks && tries < max_tries {
        tries += 1;
        let height_m = rng.range(h_lo, h_hi);
        let radius_m = (height_m * rng.range(ROCK_RADIUS_PER_HEIGHT.0, ROCK_RADIUS_PER_HEIGHT.1))
            .max(MIN_ROCK_RADIUS_M);
        let y_m = rng.range(p.rock_y_range_m.0, p.rock_y_range_m.1);
        let x_half = p.rock_x_per_y * y_m;
        let x_m = rng.range(-x_half, x_half);
        let exponent = rng.range(ROCK_EXPONENT.0, ROCK_EXPONENT.1);
        let g = &p.geometry;
        let margin = radius_m + BORDER_TAPER_M;
        if x_m - margin < g.x_min_m
            || x_m + margin > g.x_max_m()
            || y_m - margin < g.y_min_m()
            || y_m + margin > g.y_max_m
        {
            continue;
        }
        let overlaps = shapes.iter().any(|s| {
            let d = ((s.rock.x_m - x_m).powi(2) + (s.rock.y_m - y_m).powi(2)).sqrt();
            d < s.rock.radius_m + radius_m + ROCK_CLEARANCE_M
        });
        if overlaps {
            continue;
        }
        // Micrometre precision keeps rocks.json short and exact.
        let um = |v: f64| (v * 1e6).round() / 1e6;
        let (x_m, y_m, radius_m, height_m) = (um(x_m), um(y_m), um(radius_m), um(height_m));
        shapes.push(RockShape {
            rock: Rock {
                id: shapes.len(),
                x_m,
                y_m,
                radius_m,
                height_m,
            },
            base_m: ground(x_m, y_m),
            exponent,
        });
    }
    shapes
}

/// Builds the field: fBm ground (|z| ≤ roughness) tapered at the border, plus
/// superquadric rock caps z = base + h·(1 − (ρ/r)^p)^(1/p) sitting on it (a rock's
/// cap replaces the ground where it is higher).
pub fn build_field(p: &FieldParams) -> RockField {
    let g = p.geometry.clone();
    let ground_seed = p.seed ^ 0x6A09_E667_F3BC_C908;
    let roughness = p.ground_roughness_m;
    let (x0, x1, y0, y1) = (g.x_min_m, g.x_max_m(), g.y_min_m(), g.y_max_m);
    let ground = move |x: f64, y: f64| -> f64 {
        if roughness == 0.0 {
            return 0.0;
        }
        let edge = (x - x0).min(x1 - x).min(y - y0).min(y1 - y).max(0.0);
        let taper = (edge / BORDER_TAPER_M).min(1.0);
        let taper = taper * taper * (3.0 - 2.0 * taper);
        roughness
            * taper
            * f64::from(fbm2(
                ground_seed,
                x,
                y,
                GROUND_WAVELENGTH_M,
                GROUND_OCTAVES,
                GROUND_GAIN,
            ))
    };
    let shapes = place_rocks(p, ground);
    let (cols, rows) = (g.columns, g.rows);
    let mut heights = vec![0f32; cols * rows];
    let mut rock_of = vec![0u16; cols * rows];
    {
        use rayon::prelude::*;
        heights
            .par_chunks_mut(cols)
            .zip(rock_of.par_chunks_mut(cols))
            .enumerate()
            .for_each(|(j, (hrow, rrow))| {
                let y = g.y_max_m - j as f64 * g.cell_m;
                for (i, h) in hrow.iter_mut().enumerate() {
                    let x = g.x_min_m + i as f64 * g.cell_m;
                    *h = ground(x, y) as f32;
                }
                for (k, s) in shapes.iter().enumerate() {
                    let rk = &s.rock;
                    if (y - rk.y_m).abs() > rk.radius_m {
                        continue;
                    }
                    let i0 = ((rk.x_m - rk.radius_m - g.x_min_m) / g.cell_m)
                        .floor()
                        .max(0.0) as usize;
                    let i1 = (((rk.x_m + rk.radius_m - g.x_min_m) / g.cell_m).ceil() as usize)
                        .min(cols - 1);
                    for i in i0..=i1 {
                        let x = g.x_min_m + i as f64 * g.cell_m;
                        let rho =
                            ((x - rk.x_m).powi(2) + (y - rk.y_m).powi(2)).sqrt() / rk.radius_m;
                        if rho >= 1.0 {
                            continue;
                        }
                        let cap = rk.height_m * (1.0 - rho.powf(s.exponent)).powf(1.0 / s.exponent);
                        let z = (s.base_m + cap) as f32;
                        if z > hrow[i] {
                            hrow[i] = z;
                            rrow[i] = (k + 1) as u16;
                        }
                    }
                }
            });
    }
    let grid = HeightGrid {
        geometry: g,
        heights_m: heights,
    };
    finish_field(grid, shapes.into_iter().map(|s| s.rock).collect(), rock_of)
}

fn finish_field(grid: HeightGrid, rocks: Vec<Rock>, rock_of: Vec<u16>) -> RockField {
    let g = &grid.geometry;
    let (cols, rows) = (g.columns, g.rows);
    let two_cells = 2.0 * g.cell_m as f32;
    let mut grad_x = vec![0f32; cols * rows];
    let mut grad_y = vec![0f32; cols * rows];
    for j in 0..rows {
        for i in 0..cols {
            let dzdx = (grid.at(i + 1, j) - grid.at(i.saturating_sub(1), j)) / two_cells;
            // Row index grows towards −y.
            let dzdy = (grid.at(i, j.saturating_sub(1)) - grid.at(i, j + 1)) / two_cells;
            grad_x[j * cols + i] = dzdx;
            grad_y[j * cols + i] = dzdy;
        }
    }
    let block_columns = cols.div_ceil(BLOCK_CELLS);
    let block_rows = rows.div_ceil(BLOCK_CELLS);
    let mut block_max = vec![f32::NEG_INFINITY; block_columns * block_rows];
    for bj in 0..block_rows {
        for bi in 0..block_columns {
            let mut m = f32::NEG_INFINITY;
            for j in bj * BLOCK_CELLS..=((bj + 1) * BLOCK_CELLS).min(rows - 1) {
                for i in bi * BLOCK_CELLS..=((bi + 1) * BLOCK_CELLS).min(cols - 1) {
                    m = m.max(grid.heights_m[j * cols + i]);
                }
            }
            block_max[bj * block_columns + bi] = m;
        }
    }
    let (mut z_min, mut z_max) = (0.0f64, 0.0f64);
    for &h in &grid.heights_m {
        z_min = z_min.min(f64::from(h));
        z_max = z_max.max(f64::from(h));
    }
    RockField {
        grid,
        rocks,
        grad_x,
        grad_y,
        rock_of,
        block_max,
        block_columns,
        block_rows,
        z_min_m: z_min,
        z_max_m: z_max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(seed: u64, rocks: usize) -> FieldParams {
        FieldParams {
            seed,
            rocks,
            rock_height_m: (0.05, 0.45),
            ground_roughness_m: 0.03,
            geometry: SampleGrid {
                x_min_m: -3.0,
                y_max_m: 6.0,
                cell_m: 0.02,
                columns: 301,
                rows: 301,
            },
            rock_y_range_m: (1.5, 5.0),
            rock_x_per_y: 0.5,
        }
    }

    #[test]
    fn rocks_stand_their_height_above_the_ground() {
        let f = build_field(&params(11, 8));
        assert_eq!(f.rocks.len(), 8);
        for r in &f.rocks {
            let top = f.grid.height_at(r.x_m, r.y_m).unwrap();
            // Ground beside the rock, just outside its footprint.
            let beside = f.grid.height_at(r.x_m + r.radius_m + 0.05, r.y_m).unwrap();
            assert!(
                top - beside > r.height_m - 0.08,
                "rock {r:?}: top {top}, beside {beside}"
            );
            assert!((0.05..=0.45).contains(&r.height_m));
        }
        assert!(f.z_max_m <= 0.45 + 0.03 + 1e-6);
    }

    #[test]
    fn ground_stays_within_its_roughness() {
        let f = build_field(&params(5, 0));
        assert!(f.z_max_m <= 0.03 + 1e-6 && f.z_min_m >= -0.03 - 1e-6);
        assert!(f.z_max_m - f.z_min_m > 0.005, "ground is not rough at all");
    }
}
