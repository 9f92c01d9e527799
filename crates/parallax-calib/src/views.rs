//! From image pairs to the views a calibration uses: the board detected in every image
//! (in parallel), then, in name order, each pair kept or dropped with the reason, the
//! image size checked to be one for all, and `BoardSize::Auto` fixed by the first pair
//! found (later pairs must show the same board).

use std::path::{Path, PathBuf};

use parallax_stereo::ImageSize;
use rayon::prelude::*;

use crate::report::{DroppedView, UsedView};
use crate::{find_chessboard, BoardCorners, BoardSize, CalibrateError, DetectParams, NotFound};

/// Fewest views a stereo calibration is attempted with.
pub const MIN_VIEWS: usize = 3;

/// One image's size and its board (or why none was found).
pub type Detection = (ImageSize, Result<BoardCorners, NotFound>);

/// The views of a set of pairs.
#[derive(Debug)]
pub struct ViewSelection {
    pub size: ImageSize,
    pub used: Vec<UsedView>,
    pub dropped: Vec<DroppedView>,
    /// The board's inner corners (cols, rows), once found.
    pub board: Option<(usize, usize)>,
    /// Board sizes seen that were not the one asked for ("7x5"), sorted, once each.
    pub wrong_sizes: Vec<String>,
}

/// Loads and detects the board in both images of every pair, in parallel;
/// `on_pair_done` is called after each pair (progress).
pub fn detect_pairs(
    pairs: &[(PathBuf, PathBuf)],
    board: BoardSize,
    params: &DetectParams,
    on_pair_done: &(dyn Fn() + Sync),
) -> Result<Vec<[Detection; 2]>, CalibrateError> {
    let detect = |p: &Path| -> Result<Detection, CalibrateError> {
        let img = parallax_image::load_gray(p).map_err(|e| CalibrateError::Image {
            path: p.to_path_buf(),
            message: e.to_string(),
        })?;
        let size = ImageSize {
            width: img.width(),
            height: img.height(),
        };
        Ok((size, find_chessboard(&img, board, params)))
    };
    pairs
        .par_iter()
        .map(|(l, r)| {
            let pair = [detect(l)?, detect(r)?];
            on_pair_done();
            Ok(pair)
        })
        .collect()
}

/// Keeps the pairs whose board was found in both images, in name order, and says why the
/// others were dropped. Errors when the images differ in size (naming both) or there are
/// no pairs.
pub fn select_views(
    pairs: &[(PathBuf, PathBuf)],
    detected: Vec<[Detection; 2]>,
    board: BoardSize,
) -> Result<ViewSelection, CalibrateError> {
    let mut size: Option<(ImageSize, &PathBuf)> = None;
    let mut board_found = match board {
        BoardSize::Fixed { cols, rows } => Some((cols, rows)),
        BoardSize::Auto => None,
    };
    let (mut used, mut dropped, mut wrong_sizes) = (Vec::new(), Vec::new(), Vec::new());
    for ((l, r), [(ls, lf), (rs, rf)]) in pairs.iter().zip(detected) {
        for (p, this) in [(l, ls), (r, rs)] {
            match size {
                None => size = Some((this, p)),
                Some((s, first)) if s != this => {
                    return Err(CalibrateError::ImageSize {
                        name: p.display().to_string(),
                        first: first.display().to_string(),
                        width: this.width,
                        height: this.height,
                        first_width: s.width,
                        first_height: s.height,
                    })
                }
                _ => {}
            }
        }
        let mut found = [lf, rf];
        // --board auto: the first pair found sets the size the others must show
        if let Some((cols, rows)) = board_found {
            for f in found.iter_mut() {
                if let Ok(c) = f {
                    if (c.cols, c.rows) != (cols, rows) {
                        *f = Err(NotFound::WrongSize {
                            found_cols: c.cols,
                            found_rows: c.rows,
                        });
                    }
                }
            }
        }
        let reason = match (&found[0], &found[1]) {
            (Ok(a), Ok(b)) if (a.cols, a.rows) == (b.cols, b.rows) => {
                board_found.get_or_insert((a.cols, a.rows));
                used.push(UsedView {
                    left: l.display().to_string(),
                    right: r.display().to_string(),
                    corners_left: a.points.clone(),
                    corners_right: b.points.clone(),
                });
                continue;
            }
            (Ok(a), Ok(b)) => format!(
                "the left image shows a {}x{} board, the right a {}x{}",
                a.cols, a.rows, b.cols, b.rows
            ),
            (Err(e), Ok(_)) => format!("left image: {e}"),
            (Ok(_), Err(e)) => format!("right image: {e}"),
            (Err(a), Err(b)) if a == b => format!("both images: {a}"),
            (Err(a), Err(b)) => format!("left image: {a}; right image: {b}"),
        };
        for e in found.iter().filter_map(|f| f.as_ref().err()) {
            if let NotFound::WrongSize {
                found_cols,
                found_rows,
            } = e
            {
                wrong_sizes.push(format!("{found_cols}x{found_rows}"));
            }
        }
        dropped.push(DroppedView {
            left: l.display().to_string(),
            right: r.display().to_string(),
            reason,
        });
    }
    let (size, _) = size.ok_or(CalibrateError::TooFewViews {
        found: 0,
        needed: MIN_VIEWS,
    })?;
    wrong_sizes.sort();
    wrong_sizes.dedup();
    Ok(ViewSelection {
        size,
        used,
        dropped,
        board: board_found,
        wrong_sizes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: ImageSize = ImageSize {
        width: 640,
        height: 480,
    };

    fn board(cols: usize, rows: usize) -> Result<BoardCorners, NotFound> {
        Ok(BoardCorners {
            cols,
            rows,
            points: vec![[1.0, 2.0]; cols * rows],
        })
    }

    fn names(n: usize) -> Vec<(PathBuf, PathBuf)> {
        (0..n)
            .map(|i| (format!("l{i}.png").into(), format!("r{i}.png").into()))
            .collect()
    }

    #[test]
    fn pairs_are_kept_or_dropped_with_reasons_and_auto_locks_the_first_board() {
        let none = || Err(NotFound::NoGrid { candidates: 3 });
        let detected = vec![
            [(SIZE, board(9, 6)), (SIZE, board(9, 6))],
            [(SIZE, none()), (SIZE, board(9, 6))],
            [(SIZE, board(7, 5)), (SIZE, board(7, 5))],
            [(SIZE, board(9, 6)), (SIZE, board(9, 6))],
        ];
        let v = select_views(&names(4), detected, BoardSize::Auto).unwrap();
        assert_eq!(v.size, SIZE);
        assert_eq!(v.board, Some((9, 6)));
        assert_eq!(v.used.len(), 2);
        assert_eq!(v.used[1].left, "l3.png");
        assert_eq!(v.dropped.len(), 2);
        assert!(
            v.dropped[0].reason.starts_with("left image:"),
            "{:?}",
            v.dropped
        );
        assert_eq!(v.wrong_sizes, ["7x5"]);
    }

    #[test]
    fn images_of_another_size_are_an_error_naming_both() {
        let other = ImageSize {
            width: 320,
            height: 240,
        };
        let detected = vec![
            [(SIZE, board(9, 6)), (SIZE, board(9, 6))],
            [(other, board(9, 6)), (SIZE, board(9, 6))],
        ];
        let e = select_views(&names(2), detected, BoardSize::Auto)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("l1.png is 320x240") && e.contains("l0.png is 640x480"),
            "{e}"
        );
        let empty = select_views(&[], Vec::new(), BoardSize::Auto);
        assert!(matches!(empty, Err(CalibrateError::TooFewViews { .. })));
    }
}
