//! `parallax calibrate`: chessboard pairs → a stereo rig file (OpenCV YAML, ROS
//! camera_info pair, Parallax TOML) and a report (text, `--json`, `--plot`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use parallax_calib::report::{to_calibration, BoardReport, CalibrationReport, UsedView};
use parallax_calib::views::{detect_pairs, select_views, ViewSelection, MIN_VIEWS};
use parallax_calib::{calibrate_stereo, object_points, BoardSize, DetectParams};
use parallax_stereo::calib::{
    calibration_to_opencv_yaml, calibration_to_ros_yaml, calibration_to_toml,
};
use parallax_stereo::DistortionModel;

/// Output formats of the rig.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// From --out's name: .toml is Parallax TOML, anything else OpenCV YAML.
    Auto,
    /// OpenCV FileStorage YAML (M1, D1, M2, D2, R, T, R1, R2, P1, P2, Q).
    Opencv,
    /// Two ROS camera_info YAML files, OUT_left.yaml and OUT_right.yaml.
    Ros,
    /// Parallax TOML.
    Toml,
    /// All three: OUT.yaml (OpenCV), OUT_left.yaml + OUT_right.yaml (ROS), OUT.toml.
    All,
}

/// Lens models to calibrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// k1 k2 p1 p2 k3 (OpenCV's default).
    PlumbBob,
    /// k1 k2 p1 p2 k3 k4 k5 k6 (OpenCV CALIB_RATIONAL_MODEL).
    RationalPolynomial,
    /// Fisheye k1..k4 on the angle (OpenCV fisheye).
    Equidistant,
}

impl Model {
    /// The coefficient names in OpenCV order.
    fn coefficient_names(self) -> &'static [&'static str] {
        match self {
            Self::PlumbBob => &["k1", "k2", "p1", "p2", "k3"],
            Self::RationalPolynomial => &["k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"],
            Self::Equidistant => &["k1", "k2", "k3", "k4"],
        }
    }

    fn distortion(self) -> DistortionModel {
        match self {
            Self::PlumbBob => DistortionModel::PlumbBob,
            Self::RationalPolynomial => DistortionModel::RationalPolynomial,
            Self::Equidistant => DistortionModel::Equidistant,
        }
    }
}

/// Arguments of `parallax calibrate`.
#[derive(clap::Args)]
pub struct Args {
    /// Left images: a file pattern (`*` and `?` in the file name, quoted), sorted by name
    /// and paired with --right's in order.
    #[arg(long)]
    pub left: String,
    /// Right images: a file pattern, as --left; the counts must be equal.
    #[arg(long)]
    pub right: String,
    /// Inner corners of the chessboard, COLSxROWS (OpenCV's patternSize, e.g. 9x6 for a
    /// 10x7-square board), or `auto` to take the size the images show.
    #[arg(long)]
    pub board: String,
    /// Side of one square, metres (sets the unit of T).
    #[arg(long)]
    pub square_m: f64,
    /// The rig file to write (see --format).
    #[arg(long)]
    pub out: PathBuf,
    /// Format of the rig file.
    #[arg(long, value_enum, default_value_t = Format::Auto)]
    pub format: Format,
    /// Distortion model calibrated for both cameras.
    #[arg(long, value_enum, default_value_t = Model::PlumbBob)]
    pub model: Model,
    /// Distortion coefficients held at 0, by name, comma-separated (plumb_bob and rational:
    /// k1 k2 p1 p2 k3 [k4 k5 k6]; equidistant: k1..k4), e.g. `k3` (OpenCV's
    /// CALIB_FIX_K3), or `none` to fit all. Default: all are fitted, except that when the
    /// corners cover less than half of the image the radial terms above k1 are held at 0
    /// (k2, k3 for plumb_bob), which the boards cannot constrain where the scene is.
    #[arg(long, value_delimiter = ',')]
    pub fix: Vec<String>,
    /// Half side of the sub-pixel refinement window, px (the window is 2N+1 square;
    /// 11 is OpenCV's samples' cornerSubPix winSize).
    #[arg(long, default_value_t = 11)]
    pub subpix_half_window: usize,
    /// Also write the report as JSON (keys rms_px, views_used, views_dropped, views with
    /// per-view RMS, corners and residuals, dropped with the reasons, coverage, …).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also write a PNG of the corners' coverage of both images and their residuals.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Files matching the glob `pattern` (`*`, `?`, `[..]`, through the `glob` crate), sorted
/// by name; a pattern without wildcards names one file.
pub fn expand_pattern(flag: &str, pattern: &str) -> anyhow::Result<Vec<PathBuf>> {
    let path = Path::new(pattern);
    if !pattern.contains(['*', '?', '[']) {
        if path.is_file() {
            return Ok(vec![path.to_path_buf()]);
        }
        bail!("{flag} {pattern}: no such file");
    }
    let paths = glob::glob(pattern)
        .with_context(|| format!("{flag} {pattern}: not a valid file pattern"))?;
    let mut out = Vec::new();
    for entry in paths {
        let p = entry.with_context(|| format!("{flag} {pattern}: cannot read a matching path"))?;
        if p.is_file() {
            out.push(p);
        }
    }
    out.sort();
    if out.is_empty() {
        bail!("{flag} {pattern}: matches no file");
    }
    Ok(out)
}

/// The files a format writes for `--out`.
fn output_paths(out: &Path, format: Format) -> Vec<(Format, PathBuf)> {
    let stem = out.with_extension("");
    let side = |s: &str| {
        let name = format!(
            "{}_{s}.yaml",
            stem.file_name().and_then(|n| n.to_str()).unwrap_or("rig")
        );
        stem.with_file_name(name)
    };
    match format {
        Format::Auto if out.extension().is_some_and(|e| e == "toml") => {
            vec![(Format::Toml, out.to_path_buf())]
        }
        Format::Auto | Format::Opencv => vec![(Format::Opencv, out.to_path_buf())],
        Format::Toml => vec![(Format::Toml, out.to_path_buf())],
        Format::Ros => vec![(Format::Ros, side("left")), (Format::Ros, side("right"))],
        Format::All => {
            vec![
                (Format::Opencv, stem.with_extension("yaml")),
                (Format::Ros, side("left")),
                (Format::Ros, side("right")),
                (Format::Toml, stem.with_extension("toml")),
            ]
        }
    }
}

fn progress(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("detecting [{bar:40}] {pos}/{len} pairs, {elapsed}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let board = BoardSize::parse(&args.board).map_err(|m| anyhow::anyhow!("--board: {m}"))?;
    if !(args.square_m.is_finite() && args.square_m > 0.0) {
        bail!(
            "--square-m {}: expected the side of a square in metres (> 0, e.g. 0.025)",
            args.square_m
        );
    }
    if !(1..=50).contains(&args.subpix_half_window) {
        bail!(
            "--subpix-half-window {}: expected 1..=50 px",
            args.subpix_half_window
        );
    }
    let names = args.model.coefficient_names();
    let mut fixed = Vec::new();
    let fix_none = args.fix.len() == 1 && args.fix[0].trim().eq_ignore_ascii_case("none");
    for f in args.fix.iter().filter(|_| !fix_none) {
        let f = f.trim().to_ascii_lowercase();
        match names.iter().position(|n| *n == f) {
            Some(i) => fixed.push(i),
            None => bail!(
                "--fix {f}: not a coefficient of {}; expected some of {}",
                args.model.distortion().ros_name(),
                names.join(", ")
            ),
        }
    }
    let lefts = expand_pattern("--left", &args.left)?;
    let rights = expand_pattern("--right", &args.right)?;
    if lefts.len() != rights.len() {
        bail!(
            "--left matches {} images but --right matches {}: pairs are taken in name order and the counts must be equal",
            lefts.len(),
            rights.len()
        );
    }
    let outputs = output_paths(&args.out, args.format);
    for (_, p) in &outputs {
        crate::out::prepare_output_file("--out", p)?;
    }
    crate::out::prepare_optional_output("--json", args.json.as_deref())?;
    crate::out::prepare_optional_output("--plot", args.plot.as_deref())?;

    let mut params = DetectParams::default();
    params.subpix.half_window = args.subpix_half_window;
    let pairs: Vec<(PathBuf, PathBuf)> =
        lefts.iter().cloned().zip(rights.iter().cloned()).collect();
    let bar = progress(pairs.len() as u64);
    let detected = detect_pairs(&pairs, board, &params, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let ViewSelection {
        size,
        used,
        dropped,
        board: board_found,
        wrong_sizes,
    } = select_views(&pairs, detected, board)?;
    if used.len() < MIN_VIEWS {
        let mut msg = format!(
            "the board was found in both images of {} pair(s) of {}; calibration needs at least {MIN_VIEWS}",
            used.len(),
            lefts.len()
        );
        if !wrong_sizes.is_empty() {
            msg.push_str(&format!(
                ". The images show boards of {} inner corners, not --board {}: is --board right?",
                wrong_sizes.join(", "),
                args.board
            ));
        }
        for d in dropped.iter().take(5) {
            msg.push_str(&format!("\n  {}: {}", d.left, d.reason));
        }
        bail!(msg);
    }
    let (cols, rows) = board_found.unwrap_or((0, 0));
    let object = object_points(cols, rows, args.square_m);
    let left: Vec<Vec<[f64; 2]>> = used.iter().map(|v| v.corners_left.clone()).collect();
    let right: Vec<Vec<[f64; 2]>> = used.iter().map(|v| v.corners_right.clone()).collect();
    let model = args.model.distortion();
    let low_coverage = {
        let c = |pick: fn(&UsedView) -> &Vec<[f64; 2]>| {
            parallax_calib::report::coverage(used.iter().flat_map(|v| pick(v).iter()), size)
        };
        c(|v| &v.corners_left).min(c(|v| &v.corners_right))
    };
    if args.fix.is_empty() && low_coverage < parallax_calib::report::LOW_COVERAGE {
        fixed = parallax_calib::report::higher_radial_terms(model).to_vec();
        let held: Vec<&str> = fixed.iter().map(|&i| names[i]).collect();
        eprintln!(
            "note: the corners cover {:.0} % of the image: {} held at 0 (the boards cannot constrain them beyond their reach; --fix none fits them anyway)",
            low_coverage * 100.0,
            held.join(", ")
        );
    }
    let solution = calibrate_stereo(
        &object,
        &left,
        &right,
        size.width,
        size.height,
        model,
        &fixed,
    )
    .context("calibrating")?;
    let n_used = used.len();
    let mut report = CalibrationReport::new(
        &solution,
        used,
        dropped,
        BoardReport {
            cols,
            rows,
            square_m: args.square_m,
        },
        model,
        size,
    );
    report.held_at_zero = fixed.iter().map(|&i| names[i].to_string()).collect();
    let note = format!(
        "calibrated by parallax calibrate: {n_used} chessboard pairs ({cols}x{rows}, {} m squares), stereo RMS {:.4} px",
        args.square_m, solution.rms_px
    );
    let calib = to_calibration(&solution, size, &args.out.display().to_string(), vec![note])?;
    let mut ros_files: Option<[String; 2]> = None;
    let mut ros_index = 0;
    for (format, path) in &outputs {
        let text = match format {
            Format::Opencv => calibration_to_opencv_yaml(&calib)?,
            Format::Toml => calibration_to_toml(&calib)?,
            Format::Ros => {
                if ros_files.is_none() {
                    ros_files = Some(calibration_to_ros_yaml(&calib, ["left", "right"])?);
                }
                let files = ros_files.as_ref().map(|f| f[ros_index].clone());
                ros_index += 1;
                files.unwrap_or_default()
            }
            Format::Auto | Format::All => continue,
        };
        crate::out::write_file(path, text.as_bytes())?;
        report.outputs.push(path.display().to_string());
    }
    if let Some(plot) = &args.plot {
        let title = format!(
            "parallax calibrate: {} pairs, board {}x{}, stereo RMS {:.3} px",
            report.views_used, cols, rows, report.rms_px
        );
        let side = |left: bool| -> parallax_lab::calib_plot::CornerResiduals {
            report
                .views
                .iter()
                .flat_map(|v| {
                    let (c, r) = if left {
                        (&v.corners_left, &v.residuals_left)
                    } else {
                        (&v.corners_right, &v.residuals_right)
                    };
                    c.iter().copied().zip(r.iter().copied())
                })
                .collect()
        };
        let (l, r) = (side(true), side(false));
        parallax_lab::calib_plot::write_calib_plot(
            plot,
            &title,
            size.width,
            size.height,
            [&l, &r],
        )?;
        report.outputs.push(plot.display().to_string());
    }
    if let Some(json) = &args.json {
        report.outputs.push(json.display().to_string());
        let text = serde_json::to_string_pretty(&report)?;
        crate::out::write_file(json, text.as_bytes())?;
    }
    out!("{}", report.to_text());
    outln!("wrote {}", report.outputs.join(", "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_expand_to_sorted_files_and_name_their_flag_when_empty() {
        let dir = std::env::temp_dir().join(format!("parallax-glob-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for n in ["left02.jpg", "left01.jpg", "right01.jpg", "left01.jpgx"] {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        let pattern = format!("{}/left??.jpg", dir.display());
        let got = expand_pattern("--left", &pattern).unwrap();
        let names: Vec<_> = got
            .iter()
            .map(|p| p.file_name().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["left01.jpg", "left02.jpg"]);
        let none = format!("{}/none*.jpg", dir.display());
        let err = expand_pattern("--right", &none).unwrap_err().to_string();
        assert!(
            err.contains("--right") && err.contains("matches no file"),
            "{err}"
        );
        let bad = format!("{}/left[.jpg", dir.display());
        assert!(expand_pattern("--left", &bad).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn formats_name_their_files() {
        let o = output_paths(Path::new("d/rig.yaml"), Format::All);
        let names: Vec<String> = o.iter().map(|(_, p)| p.display().to_string()).collect();
        assert_eq!(
            names,
            [
                "d/rig.yaml",
                "d/rig_left.yaml",
                "d/rig_right.yaml",
                "d/rig.toml"
            ]
        );
        let o = output_paths(Path::new("rig.toml"), Format::Auto);
        assert_eq!(o[0].0, Format::Toml);
    }
}
