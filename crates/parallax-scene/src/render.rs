//! Ray casting of the rock field: ray-march against the bilinear height grid with
//! block-maximum skipping and bisection refinement, Lambert shading under a sun,
//! multi-octave noise albedo, N×N supersampling and Gaussian sensor noise.

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};
use rayon::prelude::*;

use crate::camera::RigCamera;
use crate::field::{bilinear, RockField, BLOCK_CELLS};
use crate::noise::{fbm3_filtered, hash_gaussian, hash_unit};

/// Bisection steps after the march brackets the surface.
const BISECTION_STEPS: usize = 30;
/// March step as a fraction of a grid cell (horizontal).
const MARCH_STEP_CELLS: f64 = 0.5;
/// Rays that reach no surface within this depth see the sky.
const FAR_DEPTH_M: f64 = 2000.0;
/// Shading: ambient fraction and exposure gain (radiance → [0, 1] grey).
const AMBIENT: f64 = 0.3;
const EXPOSURE_GAIN: f64 = 1.35;
/// Sky grey level at the horizon and its rise per radian of elevation.
const SKY_GREY: f64 = 205.0;
const SKY_GREY_PER_RAD: f64 = 60.0;
/// Albedo texture: mean, contrast, largest wavelength and octaves.
const GROUND_ALBEDO: f64 = 0.42;
const GROUND_CONTRAST: f64 = 0.55;
const TEXTURE_WAVELENGTH_M: f64 = 0.6;
const TEXTURE_OCTAVES: usize = 9;
const TEXTURE_GAIN: f32 = 0.8;
/// Fine "grit" texture (gravel-scale detail that keeps near ground matchable).
const GRIT_WAVELENGTH_M: f64 = 0.05;
const GRIT_OCTAVES: usize = 4;
const GRIT_CONTRAST: f64 = 0.45;
const ROCK_ALBEDO_RANGE: (f64, f64) = (0.3, 0.65);

/// What the shader needs besides the field.
#[derive(Clone, Debug)]
pub struct Lighting {
    /// Unit vector towards the sun (ground frame).
    pub sun: [f64; 3],
    pub seed: u64,
}

impl Lighting {
    pub fn new(seed: u64, elevation_deg: f64, azimuth_deg: f64) -> Self {
        let (se, ce) = elevation_deg.to_radians().sin_cos();
        let (sa, ca) = azimuth_deg.to_radians().sin_cos();
        Self {
            sun: [ce * sa, ce * ca, se],
            seed,
        }
    }
}

/// Result of casting one ray: depth along the optical axis and hit point.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub depth_m: f64,
    pub point_m: [f64; 3],
}

#[inline]
fn at(o: &[f64; 3], d: &[f64; 3], t: f64) -> [f64; 3] {
    [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]]
}

impl RockField {
    #[inline]
    fn surface(&self, x: f64, y: f64) -> f64 {
        let g = &self.grid.geometry;
        let (u, v) = g.to_grid(x, y);
        f64::from(bilinear(&self.grid.heights_m, g.columns, g.rows, u, v))
    }

    /// The first intersection of the ray o + t·d (t = depth) with the terrain: the
    /// grid inside its extent, the plane z = 0 beyond it.
    pub fn cast(&self, o: &[f64; 3], d: &[f64; 3]) -> Option<Hit> {
        if d[2] >= -1e-12 {
            return None;
        }
        let g = &self.grid.geometry;
        // Where the horizontal projection of the ray leaves the grid (the camera is
        // inside it, so the ray never comes back).
        let mut t_exit = f64::INFINITY;
        for (lo, hi, ok, dk) in [
            (g.x_min_m, g.x_max_m(), o[0], d[0]),
            (g.y_min_m(), g.y_max_m, o[1], d[1]),
        ] {
            if dk > 0.0 {
                t_exit = t_exit.min((hi - ok) / dk);
            } else if dk < 0.0 {
                t_exit = t_exit.min((lo - ok) / dk);
            }
        }
        let inside = g.contains(o[0], o[1]);
        let descend = -d[2];
        let t_top = ((o[2] - self.z_max_m) / descend).max(0.0);
        let t_bottom = (o[2] - self.z_min_m) / descend;
        if inside && t_top < t_exit {
            let t_end = t_bottom.min(t_exit);
            // At t_bottom the ray is at the field's lowest height, so if the march found
            // no crossing by then (rounding), the surface is there.
            let found = self
                .march(o, d, t_top, t_end)
                .or((t_bottom <= t_exit).then_some(t_end));
            if let Some(t) = found {
                return Some(Hit {
                    depth_m: t,
                    point_m: at(o, d, t),
                });
            }
        }
        // Beyond the grid: the plane z = 0.
        let t_plane = o[2] / descend;
        if (t_plane >= t_exit || !inside) && t_plane < FAR_DEPTH_M {
            let mut p = at(o, d, t_plane);
            p[2] = 0.0;
            return Some(Hit {
                depth_m: t_plane,
                point_m: p,
            });
        }
        None
    }

    fn march(&self, o: &[f64; 3], d: &[f64; 3], t_start: f64, t_end: f64) -> Option<f64> {
        let g = &self.grid.geometry;
        let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-12);
        let dt = MARCH_STEP_CELLS * g.cell_m / horizontal;
        let block_m = BLOCK_CELLS as f64 * g.cell_m;
        let f = |t: f64| {
            let p = at(o, d, t);
            p[2] - self.surface(p[0], p[1])
        };
        let mut t = t_start;
        let mut f_prev = f(t);
        if f_prev <= 0.0 {
            return Some(t);
        }
        while t < t_end {
            // Block skip: if the ray stays above this block's maximum until it leaves
            // the block, jump to the block's exit.
            let p = at(o, d, t);
            let (u, v) = g.to_grid(p[0], p[1]);
            let bi = (u.max(0.0) as usize / BLOCK_CELLS).min(self.block_columns - 1);
            let bj = (v.max(0.0) as usize / BLOCK_CELLS).min(self.block_rows - 1);
            let bx0 = g.x_min_m + bi as f64 * block_m;
            let by1 = g.y_max_m - bj as f64 * block_m;
            let mut t_block = f64::INFINITY;
            if d[0] > 0.0 {
                t_block = t_block.min((bx0 + block_m - o[0]) / d[0]);
            } else if d[0] < 0.0 {
                t_block = t_block.min((bx0 - o[0]) / d[0]);
            }
            if d[1] > 0.0 {
                t_block = t_block.min((by1 - o[1]) / d[1]);
            } else if d[1] < 0.0 {
                t_block = t_block.min((by1 - block_m - o[1]) / d[1]);
            }
            let t_block = t_block.min(t_end);
            let z_at_exit = o[2] + t_block * d[2];
            if z_at_exit > f64::from(self.block_max[bj * self.block_columns + bi]) && t_block > t {
                t = t_block + 1e-9 * t_block.max(1.0);
                f_prev = f(t.min(t_end));
                if f_prev <= 0.0 {
                    return Some(self.refine(&f, t_block, t.min(t_end)));
                }
                continue;
            }
            let t_next = (t + dt).min(t_end);
            let f_next = f(t_next);
            if f_next <= 0.0 {
                return Some(self.refine(&f, t, t_next));
            }
            if t_next >= t_end {
                break;
            }
            t = t_next;
            f_prev = f_next;
        }
        let _ = f_prev;
        None
    }

    /// Bisection on [a, b] with f(a) > 0 ≥ f(b), then a final secant step.
    fn refine(&self, f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        let (mut fa, mut fb) = (f(a), f(b));
        for _ in 0..BISECTION_STEPS {
            let m = 0.5 * (a + b);
            let fm = f(m);
            if fm > 0.0 {
                a = m;
                fa = fm;
            } else {
                b = m;
                fb = fm;
            }
        }
        if fa - fb > 0.0 {
            a + (b - a) * fa / (fa - fb)
        } else {
            b
        }
    }

    fn normal(&self, p: &[f64; 3]) -> [f64; 3] {
        let g = &self.grid.geometry;
        if !g.contains(p[0], p[1]) {
            return [0.0, 0.0, 1.0];
        }
        let (u, v) = g.to_grid(p[0], p[1]);
        let gx = f64::from(bilinear(&self.grad_x, g.columns, g.rows, u, v));
        let gy = f64::from(bilinear(&self.grad_y, g.columns, g.rows, u, v));
        let n = (gx * gx + gy * gy + 1.0).sqrt();
        [-gx / n, -gy / n, 1.0 / n]
    }

    fn albedo(&self, p: &[f64; 3], footprint_m: f64, light: &Lighting) -> f64 {
        let g = &self.grid.geometry;
        let rock = if g.contains(p[0], p[1]) {
            let (u, v) = g.to_grid(p[0], p[1]);
            let (i, j) = (u.round() as usize, v.round() as usize);
            self.rock_of[j.min(g.rows - 1) * g.columns + i.min(g.columns - 1)]
        } else {
            0
        };
        if rock == 0 {
            let n = fbm3_filtered(
                light.seed ^ 0xA1B2,
                *p,
                TEXTURE_WAVELENGTH_M,
                TEXTURE_OCTAVES,
                TEXTURE_GAIN,
                footprint_m,
            );
            let grit = fbm3_filtered(
                light.seed ^ 0xE5F6,
                *p,
                GRIT_WAVELENGTH_M,
                GRIT_OCTAVES,
                TEXTURE_GAIN,
                footprint_m,
            );
            GROUND_ALBEDO
                * (1.0 + GROUND_CONTRAST * f64::from(n) * 1.6 + GRIT_CONTRAST * f64::from(grit))
        } else {
            let base = ROCK_ALBEDO_RANGE.0
                + (ROCK_ALBEDO_RANGE.1 - ROCK_ALBEDO_RANGE.0)
                    * hash_unit(light.seed ^ (u64::from(rock) << 20));
            let n = fbm3_filtered(
                light.seed ^ 0xC3D4,
                *p,
                TEXTURE_WAVELENGTH_M * 0.5,
                TEXTURE_OCTAVES,
                TEXTURE_GAIN,
                footprint_m,
            );
            base * (1.0 + 0.7 * f64::from(n) * 1.6)
        }
        .clamp(0.02, 1.0)
    }

    /// Radiance in [0, 1] at a hit seen with a surface footprint of `footprint_m`.
    pub fn shade(&self, hit: &Hit, footprint_m: f64, light: &Lighting) -> f64 {
        let n = self.normal(&hit.point_m);
        let s = &light.sun;
        let lambert = (n[0] * s[0] + n[1] * s[1] + n[2] * s[2]).max(0.0);
        let a = self.albedo(&hit.point_m, footprint_m, light);
        (EXPOSURE_GAIN * a * (AMBIENT + (1.0 - AMBIENT) * lambert)).clamp(0.0, 1.0)
    }
}

fn sky_grey(d: &[f64; 3]) -> f64 {
    let elevation = (d[2] / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .asin()
        .max(0.0);
    (SKY_GREY + SKY_GREY_PER_RAD * elevation).min(250.0)
}

/// One rendered view: grey image and, for the pixel-centre rays, the depth (inf = sky).
pub struct View {
    pub image: GrayImage,
    pub depth_m: Image<f32>,
}

/// Relative depth jump between 4-neighbours that marks a silhouette pixel for
/// supersampling.
const EDGE_DEPTH_RATIO: f64 = 0.02;

fn sample(
    field: &RockField,
    cam: &RigCamera,
    light: &Lighting,
    u: f64,
    v: f64,
    samples_per_side: usize,
) -> (f64, Option<Hit>) {
    let d = cam.ray(u, v);
    match field.cast(&cam.position_m, &d) {
        Some(hit) => {
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let footprint = hit.depth_m * len / (cam.focal_px * samples_per_side as f64);
            (255.0 * field.shade(&hit, footprint, light), Some(hit))
        }
        None => (sky_grey(&d), None),
    }
}

/// Renders a view `width × height` with adaptive anti-aliasing: every pixel's
/// centre ray gives its depth and, with the texture filtered to the pixel's
/// footprint, its grey level; pixels on a silhouette (a depth jump of more than 2 %
/// to a 4-neighbour, or sky next to ground) are re-rendered with `supersample`²
/// samples (odd, so the centre sample is the pixel-centre ray). Gaussian noise of
/// `noise_sigma` grey levels is keyed on (seed, view, pixel).
#[allow(clippy::too_many_arguments)]
pub fn render_view(
    field: &RockField,
    cam: &RigCamera,
    width: usize,
    height: usize,
    supersample: usize,
    noise_sigma: f64,
    light: &Lighting,
    view_key: u64,
) -> View {
    let n = supersample.max(1) | 1;
    let offsets: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64 - 0.5).collect();
    let mut grey = vec![0f64; width * height];
    let mut depth = vec![INVALID_DISPARITY; width * height];
    grey.par_chunks_mut(width)
        .zip(depth.par_chunks_mut(width))
        .enumerate()
        .for_each(|(v, (grow, drow))| {
            for u in 0..width {
                let (value, hit) = sample(field, cam, light, u as f64, v as f64, 1);
                grow[u] = value;
                if let Some(h) = hit {
                    drow[u] = h.depth_m as f32;
                }
            }
        });
    let is_edge = |u: usize, v: usize| {
        let z = f64::from(depth[v * width + u]);
        let neighbours = [
            (u.wrapping_sub(1), v),
            (u + 1, v),
            (u, v.wrapping_sub(1)),
            (u, v + 1),
        ];
        neighbours.iter().any(|&(x, y)| {
            if x >= width || y >= height {
                return false;
            }
            let w = f64::from(depth[y * width + x]);
            match (z.is_finite(), w.is_finite()) {
                (true, true) => (z - w).abs() > EDGE_DEPTH_RATIO * z.min(w),
                (false, false) => false,
                _ => true,
            }
        })
    };
    let edges: Vec<bool> = (0..width * height)
        .map(|k| n > 1 && is_edge(k % width, k / width))
        .collect();
    let out: Vec<u8> = grey
        .par_chunks(width)
        .enumerate()
        .flat_map_iter(|(v, grow)| {
            let edges = &edges;
            let offsets = &offsets;
            (0..width).map(move |u| {
                let mean = if edges[v * width + u] {
                    let mut sum = 0.0;
                    for oy in offsets {
                        for ox in offsets {
                            sum += sample(field, cam, light, u as f64 + ox, v as f64 + oy, n).0;
                        }
                    }
                    sum / (n * n) as f64
                } else {
                    grow[u]
                };
                let key = light.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (view_key << 56)
                    ^ ((v as u64) << 28)
                    ^ u as u64;
                let noisy = mean + noise_sigma * hash_gaussian(key);
                noisy.round().clamp(0.0, 255.0) as u8
            })
        })
        .collect();
    View {
        image: Image::from_vec(width, height, out).unwrap_or_else(|_| Image::new(width, height, 0)),
        depth_m: Image::from_vec(width, height, depth)
            .unwrap_or_else(|_| Image::new(width, height, INVALID_DISPARITY)),
    }
}
