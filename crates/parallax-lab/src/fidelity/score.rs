//! Scoring one terrain map against the truth: known range, obstacle recall, false
//! alarms, and both as a function of range.
//!
//! Definitions (all distances are ground y, forward from the point below the left
//! camera, the paper's "distance from the stereo cameras"):
//! - *visible cell*: a cell that at least one ground-truth point of the full-resolution
//!   left view falls in (occluded and out-of-view cells are not held against the map).
//! - *known range*: the map is cut into bands of `band_m` (0.5 m) in y; starting at the
//!   nearest band that has at least [`MIN_BAND_CELLS`] visible cells of which at least
//!   `known_fraction` (50 %) are known (nearer failing bands are the blind zone under the
//!   matcher's image border), the known range is the far edge of the last band of that
//!   unbroken run of passing bands. 0 when no band passes.
//! - *eligible rock*: a rock at least h_obs high whose footprint touches a visible cell
//!   and whose centre lies within the known range; *detected* when a cell that overlaps
//!   its footprint disc is unsafe. Recall = detected / eligible (none when 0 eligible).
//! - *false alarm rate*: among cells within the known range that the map knows and the
//!   truth calls safe, the fraction the map calls unsafe.
//! - *measured detection range*: over all visible rocks ≥ h_obs inside the map (not only
//!   within the known range), the y of the nearest rock that is not detected; when every
//!   one is detected, the y of the farthest (a lower bound, flagged).

use parallax_terrain::{CellClass, TerrainMap};
use serde::{Deserialize, Serialize};

use parallax_scene::Rock;

/// A band needs this many visible cells to count.
pub const MIN_BAND_CELLS: usize = 4;
/// Width of the range bins of the recall / false-alarm curves.
pub const RANGE_BIN_M: f64 = 1.0;

/// Scoring options.
#[derive(Clone, Debug)]
pub struct ScoreParams {
    pub band_m: f64,
    pub known_fraction: f64,
    pub obstacle_height_m: f64,
}

/// One range bin of a curve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RangeBin {
    pub y_from_m: f64,
    pub y_to_m: f64,
    /// Rocks (or reference-unsafe cells) eligible in this bin, and how many were found.
    pub eligible: usize,
    pub detected: usize,
    /// Safe-in-truth cells known to the map, and how many the map calls unsafe.
    pub safe_cells: usize,
    pub false_alarms: usize,
}

/// One rock ≥ h_obs that the camera sees, as the map saw it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RockObservation {
    pub id: usize,
    pub y_m: f64,
    pub height_m: f64,
    /// At least one cell over its footprint is known to the map.
    pub known: bool,
    pub detected: bool,
}

/// The scores of one map.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MapScore {
    pub known_range_m: f64,
    pub recall: Option<f64>,
    pub false_alarm_rate: Option<f64>,
    pub eligible_rocks: usize,
    pub detected_rocks: usize,
    /// Cells (reference-unsafe) used for recall when the scene has no rocks.
    pub eligible_cells: usize,
    pub measured_detection_range_m: Option<f64>,
    pub detection_range_is_lower_bound: bool,
    pub known_cells: usize,
    pub by_range: Vec<RangeBin>,
    pub rocks_seen: Vec<RockObservation>,
}

fn class_ok(map: &TerrainMap, col: usize, row: usize) -> CellClass {
    map.class(col, row)
}

/// The known range of `map` given the visible cells.
pub fn known_range_m(map: &TerrainMap, visible: &[bool], p: &ScoreParams) -> f64 {
    let g = map.geometry();
    let depth = f64::from(g.y_min_m) + g.rows as f64 * f64::from(g.cell_m);
    let bands = ((depth - f64::from(g.y_min_m)) / p.band_m).ceil() as usize;
    let mut vis = vec![0usize; bands];
    let mut known = vec![0usize; bands];
    for row in 0..g.rows {
        for col in 0..g.cols {
            let k = row * g.cols + col;
            if !visible[k] {
                continue;
            }
            let (_, y) = g.cell_centre(col, row);
            let b = ((f64::from(y) - f64::from(g.y_min_m)) / p.band_m) as usize;
            if b >= bands {
                continue;
            }
            vis[b] += 1;
            if class_ok(map, col, row) != CellClass::Unknown {
                known[b] += 1;
            }
        }
    }
    let mut range = 0.0;
    let mut started = false;
    for b in 0..bands {
        let passes =
            vis[b] >= MIN_BAND_CELLS && (known[b] as f64) >= p.known_fraction * vis[b] as f64;
        if !passes {
            if started {
                break;
            }
            continue;
        }
        started = true;
        range = f64::from(g.y_min_m) + (b + 1) as f64 * p.band_m;
    }
    range
}

/// Cells whose square overlaps the disc (x, y, r): (col, row) pairs.
fn cells_overlapping(map: &TerrainMap, x: f64, y: f64, r: f64) -> Vec<(usize, usize)> {
    let g = map.geometry();
    let c = f64::from(g.cell_m);
    let (x0, y0) = (f64::from(g.x_min_m), f64::from(g.y_min_m));
    let mut out = Vec::new();
    let i0 = (((x - r - x0) / c).floor().max(0.0)) as usize;
    let i1 = (((x + r - x0) / c).floor().max(0.0) as usize).min(g.cols.saturating_sub(1));
    let j0 = (((y - r - y0) / c).floor().max(0.0)) as usize;
    let j1 = (((y + r - y0) / c).floor().max(0.0) as usize).min(g.rows.saturating_sub(1));
    for j in j0..=j1 {
        for i in i0..=i1 {
            // Cell square [xa, xb] x [ya, yb]; closest point to the centre.
            let (xa, ya) = (x0 + i as f64 * c, y0 + j as f64 * c);
            let dx = x - x.clamp(xa, xa + c);
            let dy = y - y.clamp(ya, ya + c);
            if dx * dx + dy * dy <= r * r && j < g.rows && i < g.cols {
                // Raster rows run from the far edge.
                out.push((i, g.rows - 1 - j));
            }
        }
    }
    out
}

fn bin_of(y: f64) -> usize {
    (y.max(0.0) / RANGE_BIN_M) as usize
}

/// Scores `map` against `truth` (same geometry). With `rocks`, recall is over rocks;
/// without, over the cells `truth` calls unsafe.
pub fn score_map(
    map: &TerrainMap,
    truth: &TerrainMap,
    visible: &[bool],
    rocks: Option<&[Rock]>,
    p: &ScoreParams,
) -> MapScore {
    let g = map.geometry();
    let known_range = known_range_m(map, visible, p);
    let depth = f64::from(g.y_min_m) + g.rows as f64 * f64::from(g.cell_m);
    let nbins = (depth / RANGE_BIN_M).ceil().max(1.0) as usize;
    let mut bins: Vec<RangeBin> = (0..nbins)
        .map(|b| RangeBin {
            y_from_m: b as f64 * RANGE_BIN_M,
            y_to_m: (b + 1) as f64 * RANGE_BIN_M,
            eligible: 0,
            detected: 0,
            safe_cells: 0,
            false_alarms: 0,
        })
        .collect();
    // False alarms (and cell recall when there are no rocks).
    let (mut safe, mut alarms, mut known_cells) = (0usize, 0usize, 0usize);
    let (mut ref_unsafe, mut ref_found) = (0usize, 0usize);
    for row in 0..g.rows {
        for col in 0..g.cols {
            let (_, y) = g.cell_centre(col, row);
            let y = f64::from(y);
            let m = map.class(col, row);
            let t = truth.class(col, row);
            let b = bin_of(y).min(nbins - 1);
            if m != CellClass::Unknown {
                known_cells += 1;
            }
            if m != CellClass::Unknown && t == CellClass::Safe {
                bins[b].safe_cells += 1;
                if m == CellClass::Unsafe {
                    bins[b].false_alarms += 1;
                }
                if y <= known_range {
                    safe += 1;
                    if m == CellClass::Unsafe {
                        alarms += 1;
                    }
                }
            }
            if rocks.is_none() && t == CellClass::Unsafe && visible[row * g.cols + col] {
                bins[b].eligible += 1;
                if m == CellClass::Unsafe {
                    bins[b].detected += 1;
                }
                if y <= known_range {
                    ref_unsafe += 1;
                    if m == CellClass::Unsafe {
                        ref_found += 1;
                    }
                }
            }
        }
    }
    let (mut eligible, mut detected) = (0usize, 0usize);
    let mut per_rock: Vec<(f64, bool)> = Vec::new();
    let mut seen: Vec<RockObservation> = Vec::new();
    if let Some(rocks) = rocks {
        for r in rocks.iter().filter(|r| r.height_m >= p.obstacle_height_m) {
            let cells = cells_overlapping(map, r.x_m, r.y_m, r.radius_m);
            if !cells.iter().any(|&(i, j)| visible[j * g.cols + i]) {
                continue;
            }
            let found = cells
                .iter()
                .any(|&(i, j)| map.class(i, j) == CellClass::Unsafe);
            let known = cells
                .iter()
                .any(|&(i, j)| map.class(i, j) != CellClass::Unknown);
            per_rock.push((r.y_m, found));
            seen.push(RockObservation {
                id: r.id,
                y_m: r.y_m,
                height_m: r.height_m,
                known,
                detected: found,
            });
            let b = bin_of(r.y_m).min(nbins - 1);
            bins[b].eligible += 1;
            bins[b].detected += usize::from(found);
            if r.y_m <= known_range {
                eligible += 1;
                detected += usize::from(found);
            }
        }
    }
    per_rock.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest_miss = per_rock.iter().find(|r| !r.1).map(|r| r.0);
    let (measured, lower_bound) = match (nearest_miss, per_rock.last()) {
        (Some(y), _) => (Some(y), false),
        (None, Some(last)) => (Some(last.0), true),
        (None, None) => (None, false),
    };
    let (recall, eligible_cells) = if rocks.is_some() {
        ((eligible > 0).then(|| detected as f64 / eligible as f64), 0)
    } else {
        (
            (ref_unsafe > 0).then(|| ref_found as f64 / ref_unsafe as f64),
            ref_unsafe,
        )
    };
    MapScore {
        known_range_m: known_range,
        recall,
        false_alarm_rate: (safe > 0).then(|| alarms as f64 / safe as f64),
        eligible_rocks: eligible,
        detected_rocks: detected,
        eligible_cells,
        measured_detection_range_m: if rocks.is_some() { measured } else { None },
        detection_range_is_lower_bound: rocks.is_some() && lower_bound,
        known_cells,
        by_range: bins,
        rocks_seen: seen,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parallax_terrain::{TerrainMapper, TerrainParams};

    fn floor(y_from: f32, y_to: f32) -> Vec<[f32; 3]> {
        let mut pts = Vec::new();
        let mut y = y_from;
        while y < y_to {
            let mut x = -2.0f32;
            while x < 2.0 {
                pts.push([x, y, 0.0]);
                x += 0.03;
            }
            y += 0.03;
        }
        pts
    }

    #[test]
    fn known_range_is_the_far_edge_of_the_known_run_and_a_gap_stops_it() {
        let p = ScoreParams {
            band_m: 0.5,
            known_fraction: 0.5,
            obstacle_height_m: 0.2,
        };
        let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
        let seen = mapper.map(&floor(1.0, 8.0)).clone();
        let visible: Vec<bool> = seen
            .classes()
            .iter()
            .map(|c| *c != CellClass::Unknown)
            .collect();
        let map = mapper.map(&floor(1.0, 4.0)).clone();
        assert!((known_range_m(&map, &visible, &p) - 4.0).abs() < 1e-9);
        // A known patch beyond a gap does not extend the range.
        let mut pts = floor(1.0, 4.0);
        pts.extend(floor(6.0, 7.0));
        let map = mapper.map(&pts).clone();
        assert!((known_range_m(&map, &visible, &p) - 4.0).abs() < 1e-9);
        // Flat truth: no false alarms, no rocks, no recall.
        let s = score_map(&map, &seen, &visible, Some(&[]), &p);
        assert_eq!(s.false_alarm_rate, Some(0.0));
        assert_eq!(s.recall, None);
    }
}
