//! Chessboard detection: a saddle-point response (the Hessian's determinant, negative at
//! an X-junction) with non-maximum suppression, a ring test on every candidate (exactly
//! four light/dark sectors whose edges are two lines through the centre, which also gives
//! the two grid directions there), then grid growing from a seed with its four neighbours:
//! each next corner is predicted by extrapolating its row or column (quadratically when
//! three are known, so perspective and lens distortion are followed) and taken when a
//! candidate lies near the prediction. A board's outer corners are L-junctions, not
//! X-junctions, so the grown grid is exactly the board's inner corners. Large images are
//! box-downscaled for detection; the corners are then refined on the full image by
//! [`crate::subpix`].

use std::collections::HashMap;

use parallax_image::GrayImage;

use crate::board::{order_grid, BoardSize};
use crate::fimage::FloatImage;
use crate::subpix::{refine_corners, SubpixParams};

/// Detection settings.
#[derive(Clone, Debug)]
pub struct DetectParams {
    /// Images whose longer side exceeds this are box-downscaled for detection.
    pub max_detect_side_px: usize,
    /// Blur of the saddle response, px at detection scale.
    pub sigma_px: f64,
    /// Smallest grey-level contrast across a candidate's ring.
    pub min_contrast: f32,
    /// Sub-pixel refinement on the full-resolution image.
    pub subpix: SubpixParams,
}

impl Default for DetectParams {
    fn default() -> Self {
        Self {
            max_detect_side_px: 1024,
            sigma_px: 1.5,
            min_contrast: 20.0,
            subpix: SubpixParams::default(),
        }
    }
}

/// Corners of one board found in one image, row-major (`cols` per row), full-resolution
/// pixel coordinates, refined.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardCorners {
    pub cols: usize,
    pub rows: usize,
    pub points: Vec<[f64; 2]>,
}

/// Why no board was found in an image.
#[derive(Clone, Debug, PartialEq)]
pub enum NotFound {
    /// No chessboard-like corner grid at all.
    NoGrid { candidates: usize },
    /// A grid was found but of another size than asked.
    WrongSize {
        found_cols: usize,
        found_rows: usize,
    },
}

impl std::fmt::Display for NotFound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoGrid { candidates } => write!(
                f,
                "no chessboard found ({candidates} corner candidates, no grid of at least 3x3)"
            ),
            Self::WrongSize {
                found_cols,
                found_rows,
            } => write!(
                f,
                "found a grid of {found_cols}x{found_rows} inner corners, not the board asked for"
            ),
        }
    }
}

/// One X-junction candidate at detection scale.
#[derive(Clone, Debug)]
struct Candidate {
    x: f64,
    y: f64,
    response: f32,
    /// Passed the ring test (may seed a grid).
    strong: bool,
    /// The two edge directions (unit vectors) when strong.
    dirs: [[f64; 2]; 2],
}

/// Saddle response `Ixy² − Ixx·Iyy` of the blurred image (positive at X-junctions).
fn saddle_response(img: &FloatImage) -> FloatImage {
    let (w, h) = (img.width, img.height);
    let mut out = vec![0.0f32; w * h];
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let c = img.at(x, y);
            let ixx = img.at(x + 1, y) - 2.0 * c + img.at(x - 1, y);
            let iyy = img.at(x, y + 1) - 2.0 * c + img.at(x, y - 1);
            let ixy = (img.at(x + 1, y + 1) - img.at(x + 1, y - 1) - img.at(x - 1, y + 1)
                + img.at(x - 1, y - 1))
                * 0.25;
            out[y * w + x] = ixy * ixy - ixx * iyy;
        }
    }
    FloatImage {
        width: w,
        height: h,
        data: out,
    }
}

const RING_SAMPLES: usize = 48;

/// The ring test: around `(x, y)` at radius `r`, exactly four alternating sectors with
/// enough contrast, opposite edges about 180° apart. Returns the two edge directions.
fn ring_test(img: &FloatImage, x: f64, y: f64, r: f64, min_contrast: f32) -> Option<[[f64; 2]; 2]> {
    let mut s = [0.0f32; RING_SAMPLES];
    let step = std::f64::consts::TAU / RING_SAMPLES as f64;
    for (i, v) in s.iter_mut().enumerate() {
        let a = i as f64 * step;
        *v = img.sample(x + r * a.cos(), y + r * a.sin());
    }
    let (lo, hi) = s
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if hi - lo < min_contrast {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    let bright: Vec<bool> = s.iter().map(|&v| v > mid).collect();
    let mut edges = Vec::new();
    for i in 0..RING_SAMPLES {
        let j = (i + 1) % RING_SAMPLES;
        if bright[i] != bright[j] {
            // sub-sample position of the crossing
            let (a, b) = (s[i] - mid, s[j] - mid);
            let t = if (a - b).abs() > 1e-6 {
                a / (a - b)
            } else {
                0.5
            };
            edges.push((i as f64 + f64::from(t)) * step);
        }
    }
    if edges.len() != 4 {
        return None;
    }
    // every sector at least 2 samples wide
    for k in 0..4 {
        let d = (edges[(k + 1) % 4] - edges[k]).rem_euclid(std::f64::consts::TAU);
        if d < 2.0 * step {
            return None;
        }
    }
    let tol = 35f64.to_radians();
    let mut dirs = [[0.0; 2]; 2];
    for k in 0..2 {
        let a = edges[k];
        let b = edges[k + 2] - std::f64::consts::PI;
        let diff = angle_diff(a, b);
        if diff.abs() > tol {
            return None;
        }
        let m = a - diff * 0.5;
        dirs[k] = [m.cos(), m.sin()];
    }
    Some(dirs)
}

/// `a − b` wrapped to (−π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

fn candidates(img: &FloatImage, params: &DetectParams) -> Vec<Candidate> {
    let blurred = img.blurred(params.sigma_px);
    let resp = saddle_response(&blurred);
    let (w, h) = (resp.width, resp.height);
    let max = resp.data.iter().copied().fold(0.0f32, f32::max);
    let threshold = (max * 1e-3).max(1e-3);
    let nms = 3usize;
    let ring_img = img.blurred(0.8);
    let mut out = Vec::new();
    let border = 4;
    for y in border..h.saturating_sub(border) {
        for x in border..w.saturating_sub(border) {
            let v = resp.at(x, y);
            if v <= threshold {
                continue;
            }
            let mut is_max = true;
            'n: for yy in y.saturating_sub(nms)..=(y + nms).min(h - 1) {
                for xx in x.saturating_sub(nms)..=(x + nms).min(w - 1) {
                    let u = resp.at(xx, yy);
                    if u > v || (u == v && (yy, xx) < (y, x)) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if !is_max {
                continue;
            }
            // sub-pixel peak by a parabola in each axis
            let px = parabola(resp.at(x - 1, y), v, resp.at(x + 1, y));
            let py = parabola(resp.at(x, y - 1), v, resp.at(x, y + 1));
            let (cx, cy) = (x as f64 + px, y as f64 + py);
            let mut dirs = None;
            for r in [4.0, 6.0, 3.0, 8.0] {
                dirs = ring_test(&ring_img, cx, cy, r, params.min_contrast);
                if dirs.is_some() {
                    break;
                }
            }
            out.push(Candidate {
                x: cx,
                y: cy,
                response: v,
                strong: dirs.is_some(),
                dirs: dirs.unwrap_or([[1.0, 0.0], [0.0, 1.0]]),
            });
        }
    }
    out
}

fn parabola(a: f32, b: f32, c: f32) -> f64 {
    let den = a - 2.0 * b + c;
    if den.abs() < 1e-12 {
        0.0
    } else {
        f64::from((0.5 * (a - c) / den).clamp(-0.5, 0.5))
    }
}

/// A uniform grid over the candidates for neighbour look-ups.
struct Buckets {
    cell: f64,
    map: HashMap<(i64, i64), Vec<usize>>,
}

impl Buckets {
    fn new(c: &[Candidate], cell: f64) -> Self {
        let mut map: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (i, k) in c.iter().enumerate() {
            map.entry(((k.x / cell) as i64, (k.y / cell) as i64))
                .or_default()
                .push(i);
        }
        Self { cell, map }
    }

    fn near(&self, x: f64, y: f64, r: f64) -> impl Iterator<Item = usize> + '_ {
        let (x0, x1) = (((x - r) / self.cell) as i64, ((x + r) / self.cell) as i64);
        let (y0, y1) = (((y - r) / self.cell) as i64, ((y + r) / self.cell) as i64);
        (y0..=y1)
            .flat_map(move |by| (x0..=x1).map(move |bx| (bx, by)))
            .filter_map(|k| self.map.get(&k))
            .flatten()
            .copied()
    }
}

/// Nearest strong candidate from `c` along direction `d` (within 25°), closer than `max_d`.
fn neighbour_along(
    cands: &[Candidate],
    buckets: &Buckets,
    c: usize,
    d: [f64; 2],
    max_d: f64,
) -> Option<usize> {
    let (x, y) = (cands[c].x, cands[c].y);
    let cos_tol = 25f64.to_radians().cos();
    let mut best: Option<(f64, usize)> = None;
    for q in buckets.near(x, y, max_d) {
        if q == c || !cands[q].strong {
            continue;
        }
        let (dx, dy) = (cands[q].x - x, cands[q].y - y);
        let dist = (dx * dx + dy * dy).sqrt();
        if !(3.0..=max_d).contains(&dist) {
            continue;
        }
        if (dx * d[0] + dy * d[1]) / dist < cos_tol {
            continue;
        }
        if best.is_none_or(|(bd, _)| dist < bd) {
            best = Some((dist, q));
        }
    }
    best.map(|(_, q)| q)
}

type Grid = HashMap<(i32, i32), usize>;
/// A grid's complete rectangle: `(i0, i1, j0, j1)`, inclusive.
type Rect = (i32, i32, i32, i32);

/// Grows a grid from seed `s`; returns the cells found.
fn grow(cands: &[Candidate], buckets: &Buckets, s: usize, max_step: f64) -> Option<Grid> {
    let seed = &cands[s];
    let mut grid: Grid = HashMap::new();
    grid.insert((0, 0), s);
    for (axis, d) in seed.dirs.iter().enumerate() {
        let plus = neighbour_along(cands, buckets, s, *d, max_step)?;
        let minus = neighbour_along(cands, buckets, s, [-d[0], -d[1]], max_step)?;
        let dp = dist(&cands[plus], seed);
        let dm = dist(&cands[minus], seed);
        if dp / dm > 2.0 || dm / dp > 2.0 {
            return None;
        }
        let (a, b) = if axis == 0 {
            ((1, 0), (-1, 0))
        } else {
            ((0, 1), (0, -1))
        };
        grid.insert(a, plus);
        grid.insert(b, minus);
    }
    let mut used: std::collections::HashSet<usize> = grid.values().copied().collect();
    if used.len() != 5 {
        return None;
    }
    let pos = |g: &Grid, k: (i32, i32)| g.get(&k).map(|&i| [cands[i].x, cands[i].y]);
    loop {
        let mut added = false;
        let known: Vec<(i32, i32)> = grid.keys().copied().collect();
        let mut frontier: Vec<(i32, i32)> = Vec::new();
        for (i, j) in known {
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let t = (i + di, j + dj);
                if !grid.contains_key(&t) && !frontier.contains(&t) {
                    frontier.push(t);
                }
            }
        }
        frontier.sort_unstable();
        for t in frontier {
            // predictions from every direction the target can be extrapolated from
            let mut best_pred: Option<([f64; 2], f64, [f64; 2])> = None;
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let p0 = pos(&grid, (t.0 - di, t.1 - dj));
                let p1 = pos(&grid, (t.0 - 2 * di, t.1 - 2 * dj));
                let p2 = pos(&grid, (t.0 - 3 * di, t.1 - 3 * dj));
                let Some(a0) = p0 else { continue };
                let (pred, step) = match (p0, p1, p2) {
                    (Some(a), Some(b), Some(c)) => (
                        [
                            3.0 * a[0] - 3.0 * b[0] + c[0],
                            3.0 * a[1] - 3.0 * b[1] + c[1],
                        ],
                        ((a[0] - b[0]).hypot(a[1] - b[1])),
                    ),
                    (Some(a), Some(b), None) => (
                        [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]],
                        (a[0] - b[0]).hypot(a[1] - b[1]),
                    ),
                    (Some(a), None, _) => {
                        // the parallel step of a neighbouring line
                        let mut found = None;
                        for (pi, pj) in [(dj, di), (-dj, -di)] {
                            let q0 = pos(&grid, (t.0 - di + pi, t.1 - dj + pj));
                            let q1 = pos(&grid, (t.0 + pi, t.1 + pj));
                            if let (Some(q0), Some(q1)) = (q0, q1) {
                                found = Some((
                                    [a[0] + q1[0] - q0[0], a[1] + q1[1] - q0[1]],
                                    (q1[0] - q0[0]).hypot(q1[1] - q0[1]),
                                ));
                                break;
                            }
                        }
                        match found {
                            Some(f) => f,
                            None => continue,
                        }
                    }
                    _ => continue,
                };
                if best_pred.is_none_or(|(_, s, _)| step > s) {
                    let d = [pred[0] - a0[0], pred[1] - a0[1]];
                    best_pred = Some((pred, step, d));
                }
            }
            let Some((pred, step, along)) = best_pred else {
                continue;
            };
            let along_n = along[0].hypot(along[1]).max(1e-9);
            let cos_tol = 20f64.to_radians().cos();
            let tol = 0.3 * step;
            let mut best: Option<(f64, usize)> = None;
            for q in buckets.near(pred[0], pred[1], tol) {
                if used.contains(&q) || !cands[q].strong {
                    continue;
                }
                // one of its edges runs along the step that predicted it
                let fits = cands[q]
                    .dirs
                    .iter()
                    .any(|e| ((e[0] * along[0] + e[1] * along[1]) / along_n).abs() >= cos_tol);
                if !fits {
                    continue;
                }
                let d = (cands[q].x - pred[0]).hypot(cands[q].y - pred[1]);
                if d <= tol && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, q));
                }
            }
            if let Some((_, q)) = best {
                grid.insert(t, q);
                used.insert(q);
                added = true;
            }
        }
        if !added {
            break;
        }
        if grid.len() > 4096 {
            return None;
        }
    }
    Some(grid)
}

fn dist(a: &Candidate, b: &Candidate) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// The grid trimmed to its full rectangle: edge rows/columns less than half filled are
/// dropped; `None` unless what is left is complete.
fn full_rectangle(grid: &Grid) -> Option<Rect> {
    let (mut i0, mut i1, mut j0, mut j1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for &(i, j) in grid.keys() {
        i0 = i0.min(i);
        i1 = i1.max(i);
        j0 = j0.min(j);
        j1 = j1.max(j);
    }
    loop {
        let count_col = |i: i32| (j0..=j1).filter(|&j| grid.contains_key(&(i, j))).count();
        let count_row = |j: i32| (i0..=i1).filter(|&i| grid.contains_key(&(i, j))).count();
        let (nc, nr) = ((j1 - j0 + 1) as usize, (i1 - i0 + 1) as usize);
        if i1 < i0 || j1 < j0 {
            return None;
        }
        if 2 * count_col(i0) < nc {
            i0 += 1;
        } else if 2 * count_col(i1) < nc {
            i1 -= 1;
        } else if 2 * count_row(j0) < nr {
            j0 += 1;
        } else if 2 * count_row(j1) < nr {
            j1 -= 1;
        } else {
            break;
        }
    }
    for i in i0..=i1 {
        for j in j0..=j1 {
            if !grid.contains_key(&(i, j)) {
                return None;
            }
        }
    }
    Some((i0, i1, j0, j1))
}

/// Finds the board in `image` and refines its corners on the full-resolution image.
/// `size` is the board's inner-corner count (`cols x rows`) or `Auto` (the largest grid
/// found, at least 3x3).
pub fn find_chessboard(
    image: &GrayImage,
    size: BoardSize,
    params: &DetectParams,
) -> Result<BoardCorners, NotFound> {
    let full = FloatImage::from_gray(image);
    let longer = full.width.max(full.height);
    let factor = longer.div_ceil(params.max_detect_side_px.max(1)).max(1);
    let det = full.downscaled(factor);
    let cands = candidates(&det, params);
    let strong = cands.iter().filter(|c| c.strong).count();
    let max_step = (det.width.max(det.height) as f64) / 4.0;
    let buckets = Buckets::new(&cands, 16.0);
    let mut order: Vec<usize> = (0..cands.len()).filter(|&i| cands[i].strong).collect();
    order.sort_by(|&a, &b| cands[b].response.total_cmp(&cands[a].response));
    let mut tried = vec![false; cands.len()];
    let mut best: Option<(usize, Grid, Rect)> = None;
    let mut wrong: Option<(usize, usize)> = None;
    for &s in &order {
        if tried[s] {
            continue;
        }
        let Some(grid) = grow(&cands, &buckets, s, max_step) else {
            tried[s] = true;
            continue;
        };
        for &v in grid.values() {
            tried[v] = true;
        }
        let Some(rect) = full_rectangle(&grid) else {
            continue;
        };
        let (nc, nr) = (
            (rect.1 - rect.0 + 1) as usize,
            (rect.3 - rect.2 + 1) as usize,
        );
        if nc < 3 || nr < 3 {
            continue;
        }
        let n = nc * nr;
        match size {
            BoardSize::Fixed { cols, rows } => {
                if (nc, nr) == (cols, rows) || (nc, nr) == (rows, cols) {
                    best = Some((n, grid, rect));
                    break;
                }
                if wrong.is_none_or(|(a, b)| a * b < n) {
                    wrong = Some((nc.max(nr), nc.min(nr)));
                }
            }
            BoardSize::Auto => {
                if best.as_ref().is_none_or(|(bn, _, _)| n > *bn) {
                    best = Some((n, grid, rect));
                }
            }
        }
    }
    let Some((_, grid, rect)) = best else {
        return Err(match wrong {
            Some((found_cols, found_rows)) => NotFound::WrongSize {
                found_cols,
                found_rows,
            },
            None => NotFound::NoGrid { candidates: strong },
        });
    };
    let scale = factor as f64;
    // detection-scale pixel centres map back as x_full = (x + 0.5) s − 0.5
    let to_full = |c: &Candidate| [(c.x + 0.5) * scale - 0.5, (c.y + 0.5) * scale - 0.5];
    let mut cells: HashMap<(i32, i32), [f64; 2]> = HashMap::new();
    for i in rect.0..=rect.1 {
        for j in rect.2..=rect.3 {
            if let Some(&k) = grid.get(&(i, j)) {
                cells.insert((i - rect.0, j - rect.2), to_full(&cands[k]));
            }
        }
    }
    let nc = (rect.1 - rect.0 + 1) as usize;
    let nr = (rect.3 - rect.2 + 1) as usize;
    let wanted = match size {
        BoardSize::Fixed { cols, rows } => (cols, rows),
        BoardSize::Auto => (nc.max(nr), nc.min(nr)),
    };
    let mut points = order_grid(&full, &cells, nc, nr, wanted)?;
    refine_corners(&full, &mut points, &params.subpix);
    Ok(BoardCorners {
        cols: wanted.0,
        rows: wanted.1,
        points,
    })
}
