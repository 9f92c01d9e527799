//! Image-pair sources, separate from the engine (the paper's `StereoSource`): a list of
//! file pairs ([`FilePairSource`]) and dataset directories ([`DatasetSource`]: Middlebury
//! 2001-2006 `im2/im6`, `view1/view5`, `im3/im4`; Middlebury 2014 / ETH3D `im0/im1` with
//! `calib.txt`; KITTI `image_0/image_1` (or `colored_0/1`, `image_2/3`) with `calib/`).
//! Images load as 8-bit grey (colour → luminance); decimation by 2 or 4 scales the
//! calibration to match.

use std::path::{Path, PathBuf};

use parallax_image::{decimate_gray, load_gray, GrayImage};

use crate::calib::{load_calibration, load_kitti_projections, StereoCalibration};
use crate::error::StereoError;

/// One stereo pair, with the calibration that applies to these (possibly decimated) images.
#[derive(Clone, Debug)]
pub struct StereoPair {
    pub name: String,
    pub left: GrayImage,
    pub right: GrayImage,
    /// `None`: the pair is taken as rectified with unknown geometry (no metric cloud).
    pub calibration: Option<StereoCalibration>,
    pub left_path: Option<PathBuf>,
    pub right_path: Option<PathBuf>,
}

/// Anything that yields stereo pairs.
pub trait StereoSource {
    /// The next pair, an error for a pair that could not be read, or `None` at the end.
    fn next_pair(&mut self) -> Option<Result<StereoPair, StereoError>>;
}

fn check_decimation(factor: usize) -> Result<(), StereoError> {
    if matches!(factor, 1 | 2 | 4) {
        Ok(())
    } else {
        Err(StereoError::Param {
            name: "decimation",
            value: factor.to_string(),
            allowed: "1, 2 or 4".into(),
        })
    }
}

/// Loads a pair from two files, checks the sizes against each other and the calibration,
/// and decimates by `decimation` (1, 2, 4), scaling the calibration.
pub fn load_pair(
    left: &Path,
    right: &Path,
    calibration: Option<&StereoCalibration>,
    decimation: usize,
) -> Result<StereoPair, StereoError> {
    check_decimation(decimation)?;
    let l = load_gray(left)?;
    let r = load_gray(right)?;
    if !l.same_size(&r) {
        return Err(StereoError::PairSize {
            left: left.display().to_string(),
            right: right.display().to_string(),
            lw: l.width(),
            lh: l.height(),
            rw: r.width(),
            rh: r.height(),
        });
    }
    let calibration = match calibration {
        Some(c) => {
            let c = c
                .clone()
                .for_image_size(l.width(), l.height())
                .with_image_size(l.width(), l.height());
            c.check_image_size(l.width(), l.height(), &left.display().to_string())?;
            Some(c.scaled(decimation)?)
        }
        None => None,
    };
    let name = left
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(StereoPair {
        name,
        left: decimate_gray(&l, decimation)?,
        right: decimate_gray(&r, decimation)?,
        calibration,
        left_path: Some(left.to_path_buf()),
        right_path: Some(right.to_path_buf()),
    })
}

/// Pairs from explicit files, all with one calibration.
pub struct FilePairSource {
    pairs: std::vec::IntoIter<(PathBuf, PathBuf)>,
    calibration: Option<StereoCalibration>,
    decimation: usize,
}

impl FilePairSource {
    pub fn new(
        pairs: Vec<(PathBuf, PathBuf)>,
        calibration: Option<StereoCalibration>,
        decimation: usize,
    ) -> Result<Self, StereoError> {
        check_decimation(decimation)?;
        Ok(Self {
            pairs: pairs.into_iter(),
            calibration,
            decimation,
        })
    }
}

impl StereoSource for FilePairSource {
    fn next_pair(&mut self) -> Option<Result<StereoPair, StereoError>> {
        let (l, r) = self.pairs.next()?;
        Some(load_pair(
            &l,
            &r,
            self.calibration.as_ref(),
            self.decimation,
        ))
    }
}

/// How a dataset pair finds its calibration.
#[derive(Clone, Debug, PartialEq)]
enum CalibSpec {
    None,
    /// Any file [`load_calibration`] reads.
    File(PathBuf),
    /// A KITTI `P0..P3` file and the camera pair.
    Kitti(PathBuf, u8, u8),
}

/// One pair found in a dataset directory.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetPair {
    pub name: String,
    pub left: PathBuf,
    pub right: PathBuf,
    calib: CalibSpec,
}

impl DatasetPair {
    /// The calibration file, if the dataset has one for this pair.
    pub fn calibration_path(&self) -> Option<&Path> {
        match &self.calib {
            CalibSpec::None => None,
            CalibSpec::File(p) | CalibSpec::Kitti(p, _, _) => Some(p),
        }
    }
}

/// Middlebury file-name pairs (left, right), newest first.
const MIDDLEBURY_NAMES: [(&str, &str); 4] = [
    ("im0", "im1"),
    ("im2", "im6"),
    ("view1", "view5"),
    ("im3", "im4"),
];
const IMAGE_EXTENSIONS: [&str; 5] = ["png", "ppm", "pgm", "jpg", "jpeg"];
/// KITTI-style folder pairs and the projection matrices that belong to them.
const KITTI_DIRS: [(&str, &str, u8, u8); 4] = [
    ("image_0", "image_1", 0, 1),
    ("colored_0", "colored_1", 2, 3),
    ("image_2", "image_3", 2, 3),
    ("leftimage", "rightimage", 2, 3),
];
/// How deep [`DatasetSource::open`] looks for scene folders.
const MAX_SCAN_DEPTH: usize = 3;

fn find_image(dir: &Path, stem: &str) -> Option<PathBuf> {
    IMAGE_EXTENSIONS
        .iter()
        .map(|e| dir.join(format!("{stem}.{e}")))
        .find(|p| p.is_file())
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, StereoError> {
    let rd = std::fs::read_dir(dir).map_err(|source| StereoError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut v: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    v.sort();
    Ok(v)
}

fn scan(dir: &Path, depth: usize, out: &mut Vec<DatasetPair>) -> Result<(), StereoError> {
    let name = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for (l, r) in MIDDLEBURY_NAMES {
        if let (Some(left), Some(right)) = (find_image(dir, l), find_image(dir, r)) {
            let calib = dir.join("calib.txt");
            out.push(DatasetPair {
                name,
                left,
                right,
                calib: if calib.is_file() {
                    CalibSpec::File(calib)
                } else {
                    CalibSpec::None
                },
            });
            return Ok(());
        }
    }
    for (ld, rd, pl, pr) in KITTI_DIRS {
        let (ldir, rdir) = (dir.join(ld), dir.join(rd));
        if !(ldir.is_dir() && rdir.is_dir()) {
            continue;
        }
        for left in sorted_entries(&ldir)? {
            let Some(file) = left.file_name() else {
                continue;
            };
            let right = rdir.join(file);
            if !right.is_file()
                || find_image(
                    &ldir,
                    &left.file_stem().unwrap_or_default().to_string_lossy(),
                )
                .is_none()
            {
                continue;
            }
            let stem = left
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let frame = stem.split('_').next().unwrap_or(&stem).to_string();
            let calib = dir.join("calib").join(format!("{frame}.txt"));
            out.push(DatasetPair {
                name: format!("{name}/{stem}"),
                left,
                right,
                calib: if calib.is_file() {
                    CalibSpec::Kitti(calib, pl, pr)
                } else {
                    CalibSpec::None
                },
            });
        }
        return Ok(());
    }
    if depth < MAX_SCAN_DEPTH {
        for sub in sorted_entries(dir)? {
            if sub.is_dir() {
                scan(&sub, depth + 1, out)?;
            }
        }
    }
    Ok(())
}

/// Pairs found in a dataset directory (a scene folder, or a folder of scene folders).
pub struct DatasetSource {
    pairs: std::vec::IntoIter<DatasetPair>,
    decimation: usize,
}

impl DatasetSource {
    /// Scans `dir`; errors when it holds no pair Parallax recognises.
    pub fn open(dir: &Path, decimation: usize) -> Result<Self, StereoError> {
        check_decimation(decimation)?;
        Ok(Self {
            pairs: Self::discover(dir)?.into_iter(),
            decimation,
        })
    }

    /// The pairs `open` would yield, without loading them.
    pub fn discover(dir: &Path) -> Result<Vec<DatasetPair>, StereoError> {
        if !dir.is_dir() {
            return Err(StereoError::Dataset {
                path: dir.to_path_buf(),
                message: "not a directory".into(),
            });
        }
        let mut pairs = Vec::new();
        scan(dir, 0, &mut pairs)?;
        if pairs.is_empty() {
            return Err(StereoError::Dataset {
                path: dir.to_path_buf(),
                message: "no stereo pair found (expected Middlebury im0/im1, im2/im6, view1/view5, im3/im4 or KITTI image_0/image_1)".into(),
            });
        }
        Ok(pairs)
    }
}

fn load_dataset_pair(p: &DatasetPair, decimation: usize) -> Result<StereoPair, StereoError> {
    let calib = match &p.calib {
        CalibSpec::None => None,
        CalibSpec::File(c) => Some(load_calibration(std::slice::from_ref(c))?),
        CalibSpec::Kitti(c, l, r) => Some(load_kitti_projections(c, *l, *r)?),
    };
    let mut pair = load_pair(&p.left, &p.right, calib.as_ref(), decimation)?;
    pair.name = p.name.clone();
    Ok(pair)
}

impl StereoSource for DatasetSource {
    fn next_pair(&mut self) -> Option<Result<StereoPair, StereoError>> {
        let p = self.pairs.next()?;
        Some(load_dataset_pair(&p, self.decimation))
    }
}
