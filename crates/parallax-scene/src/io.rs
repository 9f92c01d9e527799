//! The scene directory layout (Middlebury 2014 / ETH3D, plus Parallax's ground truth):
//! `im0.png`, `im1.png`, `disp0GT.pfm`, `calib.txt` (with the extra keys
//! `camera_height_m` and `tilt_deg`), `rocks.json`, `heightGT.pfm` + `heightGT.json`.

use std::fmt::Write as _;
use std::path::Path;

use parallax_image::{load_gray, read_pfm, save_gray_png, write_pfm, Image};
use serde::{Deserialize, Serialize};

use crate::camera::SceneCalib;
use crate::error::SceneError;
use crate::field::{HeightGrid, Rock, SampleGrid};
use crate::scene::{
    Scene, CALIB_FILE, DISPARITY_FILE, HEIGHT_FILE, HEIGHT_META_FILE, LEFT_FILE, RIGHT_FILE,
    ROCKS_FILE,
};

#[derive(Serialize, Deserialize)]
struct RocksFile {
    rocks: Vec<Rock>,
}

/// `heightGT.json`: the grid geometry plus a sentence saying how to read it.
#[derive(Serialize, Deserialize)]
struct HeightMeta {
    #[serde(flatten)]
    geometry: SampleGrid,
    #[serde(default)]
    convention: String,
}

const HEIGHT_CONVENTION: &str = "heightGT.pfm holds z (m, ground frame: x right, y forward, z up, origin on the ground below the left camera). Image column i, row j (row 0 = first row a PFM reader returns, i.e. the top of the image) is at x = x_min_m + i*cell_m, y = y_max_m - j*cell_m; the surface between samples is bilinear.";

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SceneError + '_ {
    move |source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn json_err(path: &Path) -> impl FnOnce(serde_json::Error) -> SceneError + '_ {
    move |source| SceneError::Serde {
        path: path.to_path_buf(),
        source,
    }
}

/// The text of a Middlebury 2014 `calib.txt` (baseline in mm) with Parallax's extra keys.
pub fn calib_text(c: &SceneCalib) -> String {
    let mut s = String::new();
    let cam = |cx: f64| {
        format!(
            "[{:.6} 0 {:.6}; 0 {:.6} {:.6}; 0 0 1]",
            c.focal_px, cx, c.focal_px, c.cy_px
        )
    };
    let _ = writeln!(s, "cam0={}", cam(c.cx_px));
    let _ = writeln!(s, "cam1={}", cam(c.cx_px + c.doffs_px));
    let _ = writeln!(s, "doffs={}", c.doffs_px);
    let _ = writeln!(s, "baseline={:.6}", c.baseline_m * 1000.0);
    let _ = writeln!(s, "width={}", c.width);
    let _ = writeln!(s, "height={}", c.height);
    let _ = writeln!(s, "ndisp={}", c.ndisp);
    if let Some(h) = c.camera_height_m {
        let _ = writeln!(s, "camera_height_m={h}");
    }
    if let Some(t) = c.tilt_deg {
        let _ = writeln!(s, "tilt_deg={t}");
    }
    s
}

/// Parses a Middlebury 2014 / ETH3D `calib.txt` with the stereo engine's reader (the
/// same checks as `parallax disparity`); `ndisp`, `camera_height_m` and `tilt_deg` are
/// read when present.
pub fn parse_calib(text: &str, path: &Path) -> Result<SceneCalib, SceneError> {
    let file = parallax_stereo::calib::parse_middlebury(path, text)?;
    let g = file
        .calibration
        .geometry()
        .ok_or_else(|| SceneError::Missing {
            path: path.to_path_buf(),
            what: "a rectified geometry".into(),
        })?;
    let count = |key: &str| -> Result<usize, SceneError> {
        match file.number(key)? {
            None => Ok(0),
            Some(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 => Ok(v as usize),
            Some(v) => Err(SceneError::Invalid {
                path: path.to_path_buf(),
                message: format!("{key} = {v}: expected a whole number >= 0"),
            }),
        }
    };
    Ok(SceneCalib {
        width: g.width,
        height: g.height,
        focal_px: g.f_px,
        cx_px: g.cx_px,
        cy_px: g.cy_px,
        doffs_px: g.doffs_px,
        baseline_m: g.baseline_m,
        ndisp: count("ndisp")?,
        camera_height_m: file.number("camera_height_m")?,
        tilt_deg: file.number("tilt_deg")?,
    })
}

/// Writes a scene in the directory layout (creating the directory).
pub fn write_scene(scene: &Scene, dir: impl AsRef<Path>) -> Result<(), SceneError> {
    let dir = dir.as_ref();
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    save_gray_png(dir.join(LEFT_FILE), &scene.left)?;
    save_gray_png(dir.join(RIGHT_FILE), &scene.right)?;
    if let Some(d) = &scene.disparity_gt {
        write_pfm(dir.join(DISPARITY_FILE), d)?;
    }
    let calib_path = dir.join(CALIB_FILE);
    parallax_image::atomic::write_file_atomically(&calib_path, calib_text(&scene.calib).as_bytes())
        .map_err(io_err(&calib_path))?;
    if let Some(rocks) = &scene.rocks {
        let p = dir.join(ROCKS_FILE);
        let text = serde_json::to_string_pretty(&RocksFile {
            rocks: rocks.clone(),
        })
        .map_err(json_err(&p))?;
        parallax_image::atomic::write_file_atomically(&p, text.as_bytes()).map_err(io_err(&p))?;
    }
    if let Some(h) = &scene.height_gt {
        let g = &h.geometry;
        let img = Image::from_vec(g.columns, g.rows, h.heights_m.clone())?;
        write_pfm(dir.join(HEIGHT_FILE), &img)?;
        let p = dir.join(HEIGHT_META_FILE);
        let meta = HeightMeta {
            geometry: g.clone(),
            convention: HEIGHT_CONVENTION.to_string(),
        };
        let text = serde_json::to_string_pretty(&meta).map_err(json_err(&p))?;
        parallax_image::atomic::write_file_atomically(&p, text.as_bytes()).map_err(io_err(&p))?;
    }
    Ok(())
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SceneError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    serde_json::from_str(&text).map_err(json_err(path))
}

/// Loads a directory in the layout: `im0.png`, `im1.png`, `calib.txt` are required;
/// `disp0GT.pfm` (also found in ETH3D's `<parent>_gt/<scene>/`), `rocks.json` and
/// `heightGT.pfm` + `heightGT.json` are optional
/// (see [`Scene::unavailable_scores`]). Extra files and keys are ignored, so
/// Middlebury 2014 and ETH3D two-view directories load as they are; a KITTI stereo
/// directory (`image_0/`, `image_1/`, `calib/`, `disp_noc/`) is recognised too.
pub fn load_scene(dir: impl AsRef<Path>) -> Result<Scene, SceneError> {
    let dir = dir.as_ref();
    if !dir.join(LEFT_FILE).exists() && dir.join("image_0").is_dir() && dir.join("calib").is_dir() {
        return load_kitti_scene(dir);
    }
    let left = load_gray(dir.join(LEFT_FILE))?;
    let right = load_gray(dir.join(RIGHT_FILE))?;
    let calib_path = dir.join(CALIB_FILE);
    let text = std::fs::read_to_string(&calib_path).map_err(io_err(&calib_path))?;
    let mut calib = parse_calib(&text, &calib_path)?;
    if calib.width == 0 || calib.height == 0 {
        calib.width = left.width();
        calib.height = left.height();
    }
    let mut disp_path = dir.join(DISPARITY_FILE);
    if !disp_path.exists() {
        // ETH3D ships the GT beside the images: <parent>_gt/<scene>/disp0GT.pfm.
        if let (Some(parent), Some(name)) = (dir.parent(), dir.file_name()) {
            let mut gt_parent = parent.as_os_str().to_owned();
            gt_parent.push("_gt");
            let alt = Path::new(&gt_parent).join(name).join(DISPARITY_FILE);
            if alt.exists() {
                disp_path = alt;
            }
        }
    }
    let disparity_gt = if disp_path.exists() {
        Some(read_pfm(&disp_path)?)
    } else {
        None
    };
    let rocks_path = dir.join(ROCKS_FILE);
    let rocks = if rocks_path.exists() {
        Some(read_json::<RocksFile>(&rocks_path)?.rocks)
    } else {
        None
    };
    let (hp, hm) = (dir.join(HEIGHT_FILE), dir.join(HEIGHT_META_FILE));
    let height_gt = if hp.exists() && hm.exists() {
        let meta: HeightMeta = read_json(&hm)?;
        let img = read_pfm(&hp)?;
        if img.width() != meta.geometry.columns || img.height() != meta.geometry.rows {
            return Err(SceneError::Invalid {
                path: hm.clone(),
                message: format!(
                    "geometry says {}x{} but {} is {}x{}",
                    meta.geometry.columns,
                    meta.geometry.rows,
                    hp.display(),
                    img.width(),
                    img.height()
                ),
            });
        }
        Some(HeightGrid {
            geometry: meta.geometry,
            heights_m: img.into_vec(),
        })
    } else {
        None
    };
    Ok(Scene {
        name: scene_name(dir),
        dir: Some(dir.to_path_buf()),
        left,
        right,
        disparity_gt,
        calib,
        rocks,
        height_gt,
    })
}

fn scene_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string())
}

/// KITTI stereo layout (`image_0/`, `image_1/`, `calib/`, `disp_noc/`): the first frame of
/// `image_0`, its grey pair, P0/P1 from `calib/<frame>.txt` and the non-occluded GT.
pub fn load_kitti_scene(dir: &Path) -> Result<Scene, SceneError> {
    let left_dir = dir.join("image_0");
    let mut names: Vec<String> = std::fs::read_dir(&left_dir)
        .map_err(io_err(&left_dir))?
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.ends_with("_10.png"))
        .collect();
    names.sort();
    let name = names.first().cloned().ok_or_else(|| SceneError::Missing {
        path: left_dir.clone(),
        what: "a frame NNNNNN_10.png".into(),
    })?;
    let left = load_gray(left_dir.join(&name))?;
    let right = load_gray(dir.join("image_1").join(&name))?;
    let frame = name.trim_end_matches("_10.png");
    let calib_path = dir.join("calib").join(format!("{frame}.txt"));
    let text = std::fs::read_to_string(&calib_path).map_err(io_err(&calib_path))?;
    let row = |key: &str| -> Result<Vec<f64>, SceneError> {
        let (line, rest) = text
            .lines()
            .enumerate()
            .find_map(|(i, l)| l.strip_prefix(key).map(|r| (i + 1, r)))
            .ok_or_else(|| SceneError::Missing {
                path: calib_path.clone(),
                what: format!("key {key}"),
            })?;
        let v: Vec<f64> = rest
            .split_whitespace()
            .filter_map(|t| t.parse().ok())
            .collect();
        if v.len() == 12 {
            Ok(v)
        } else {
            Err(SceneError::Calib {
                path: calib_path.clone(),
                line,
                message: format!("{key} needs 12 numbers, found {}", v.len()),
            })
        }
    };
    let (p0, p1) = (row("P0:")?, row("P1:")?);
    let gt_path = dir.join("disp_noc").join(&name);
    let disparity_gt = if gt_path.exists() {
        Some(parallax_image::read_disparity_png16(&gt_path)?)
    } else {
        None
    };
    let calib = SceneCalib {
        width: left.width(),
        height: left.height(),
        focal_px: p0[0],
        cx_px: p0[2],
        cy_px: p0[6],
        doffs_px: p1[2] - p0[2],
        baseline_m: -p1[3] / p1[0],
        ndisp: 0,
        camera_height_m: None,
        tilt_deg: None,
    };
    Ok(Scene {
        name: format!("kitti_{frame}"),
        dir: Some(dir.to_path_buf()),
        left,
        right,
        disparity_gt,
        calib,
        rocks: None,
        height_gt: None,
    })
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn bad_json_names_the_file_and_keeps_serde_json_error_as_its_source() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(ROCKS_FILE);
        std::fs::write(&path, "{ \"rocks\": [1, 2").unwrap();
        let err = read_json::<RocksFile>(&path).err().unwrap();
        assert!(matches!(err, SceneError::Serde { .. }), "{err:?}");
        assert_eq!(err.to_string(), path.display().to_string());
        let cause = err.source().map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("line 1"), "{cause}");
        let missing = read_json::<RocksFile>(&dir.path().join("none.json"))
            .err()
            .unwrap();
        assert!(matches!(missing, SceneError::Io { .. }), "{missing:?}");
        assert!(missing.source().is_some());
    }
}
