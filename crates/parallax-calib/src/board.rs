//! The board: its size (inner corners, `cols x rows` as OpenCV's `patternSize`), its
//! object points (row-major, `(c s, r s, 0)`, OpenCV's convention) and the ordering of a
//! detected grid so that corner 0 is the same physical corner in every image.
//!
//! Ordering: rows run along the board's `cols` axis; the grid is made right-handed in the
//! image (x right, y down: a board seen from its front, so the object z axis points away
//! from the camera); the remaining 180° ambiguity is resolved by the colour of the corner
//! square beside corner 0 (dark), which differs between the two ends whenever `cols + rows`
//! is odd (OpenCV's 9x6: 10x7 squares). For a board with `cols + rows` even the corner
//! nearer the image's top-left corner comes first (the same in both cameras of a rig).

use std::collections::HashMap;

use crate::corners::NotFound;
use crate::fimage::FloatImage;

/// Board size to look for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoardSize {
    /// Inner corners per row (`cols`) and per column (`rows`).
    Fixed { cols: usize, rows: usize },
    /// Whatever complete grid the images show (the largest, at least 3x3).
    Auto,
}

impl BoardSize {
    /// Parses `COLSxROWS` (e.g. `9x6`) or `auto`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let t = s.trim().to_ascii_lowercase();
        if t == "auto" {
            return Ok(Self::Auto);
        }
        let (a, b) = t.split_once('x').ok_or_else(|| {
            format!("board `{s}`: expected COLSxROWS inner corners (e.g. 9x6) or auto")
        })?;
        let parse = |v: &str| {
            v.trim()
                .parse::<usize>()
                .ok()
                .filter(|&n| (2..=100).contains(&n))
        };
        match (parse(a), parse(b)) {
            (Some(cols), Some(rows)) if cols * rows >= 6 => Ok(Self::Fixed { cols, rows }),
            _ => Err(format!(
                "board `{s}`: expected COLSxROWS inner corners, each 2..=100 (e.g. 9x6), or auto"
            )),
        }
    }
}

/// Object points of a `cols x rows` board with squares of `square_m` metres, row-major.
pub fn object_points(cols: usize, rows: usize, square_m: f64) -> Vec<[f64; 3]> {
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| [c as f64 * square_m, r as f64 * square_m, 0.0]))
        .collect()
}

fn mean_around(img: &FloatImage, p: [f64; 2]) -> f32 {
    let mut acc = 0.0;
    for dy in -1..=1 {
        for dx in -1..=1 {
            acc += img.sample(p[0] + f64::from(dx), p[1] + f64::from(dy));
        }
    }
    acc / 9.0
}

/// Orders the cells `(i, j) → position` of a complete `nc x nr` grid as the board's
/// `wanted = (cols, rows)`, row-major, from the same physical corner in every image.
pub(crate) fn order_grid(
    img: &FloatImage,
    cells: &HashMap<(i32, i32), [f64; 2]>,
    nc: usize,
    nr: usize,
    wanted: (usize, usize),
) -> Result<Vec<[f64; 2]>, NotFound> {
    let (cols, rows) = wanted;
    let transposed = if (nc, nr) == (cols, rows) {
        false
    } else if (nr, nc) == (cols, rows) {
        true
    } else {
        return Err(NotFound::WrongSize {
            found_cols: nc,
            found_rows: nr,
        });
    };
    let get = |c: usize, r: usize| -> Result<[f64; 2], NotFound> {
        let key = if transposed {
            (r as i32, c as i32)
        } else {
            (c as i32, r as i32)
        };
        cells
            .get(&key)
            .copied()
            .ok_or(NotFound::NoGrid { candidates: 0 })
    };
    let mut g = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            g.push(get(c, r)?);
        }
    }
    let at = |g: &[[f64; 2]], c: usize, r: usize| g[r * cols + c];
    // right-handed in the image
    let (cc, rc) = (cols / 2, rows / 2);
    let (c1, r1) = ((cc + 1).min(cols - 1), (rc + 1).min(rows - 1));
    let (c0, r0) = (c1 - 1, r1 - 1);
    let p = at(&g, c0, r0);
    let du = sub(at(&g, c1, r0), p);
    let dv = sub(at(&g, c0, r1), p);
    if du[0] * dv[1] - du[1] * dv[0] < 0.0 {
        let flipped: Vec<[f64; 2]> = (0..rows)
            .flat_map(|r| (0..cols).map(move |c| (c, rows - 1 - r)))
            .map(|(c, r)| at(&g, c, r))
            .collect();
        g = flipped;
    }
    let rotate = if (cols + rows) % 2 == 1 {
        // the corner square diagonally outside corner 0 against its neighbour across
        // the first row's edge (the opposite colour)
        let p0 = at(&g, 0, 0);
        let du = sub(at(&g, 1, 0), p0);
        let dv = sub(at(&g, 0, 1), p0);
        let diag = add(du, dv);
        let side = sub(du, dv);
        let outer = mean_around(img, [p0[0] - 0.5 * diag[0], p0[1] - 0.5 * diag[1]]);
        let beside = mean_around(img, [p0[0] + 0.5 * side[0], p0[1] + 0.5 * side[1]]);
        outer > beside
    } else {
        let a = at(&g, 0, 0);
        let b = at(&g, cols - 1, rows - 1);
        b[0] + b[1] < a[0] + a[1]
    };
    if rotate {
        g.reverse();
    }
    Ok(g)
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn board_sizes_parse_or_say_why_not() {
        assert_eq!(
            BoardSize::parse("9x6"),
            Ok(BoardSize::Fixed { cols: 9, rows: 6 })
        );
        assert_eq!(BoardSize::parse("AUTO"), Ok(BoardSize::Auto));
        for bad in ["9", "0x6", "9x", "axb", "1x1", "9x6x2", "1000x3"] {
            assert!(BoardSize::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn object_points_are_row_major() {
        let p = object_points(3, 2, 0.5);
        assert_eq!(p.len(), 6);
        assert_eq!(p[1], [0.5, 0.0, 0.0]);
        assert_eq!(p[3], [0.0, 0.5, 0.0]);
    }
}
