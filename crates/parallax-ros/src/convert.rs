//! Conversions between ROS messages and Parallax's types: images (raw and compressed) to
//! 8-bit grey, a CameraInfo pair to a [`StereoCalibration`], and the loop's results
//! (disparity, organised cloud, terrain map) to messages. Nothing here knows a bag.

use std::path::Path;

use parallax_geometry::RobotPose;
use parallax_image::{decode_gray, luma_601, GrayImage, Image as PxImage};
use parallax_stereo::{
    calibration_from_camera_info, CameraInfoNumbers, RectifiedGeometry, StereoCalibration,
};
use parallax_terrain::{CellClass, Layer, TerrainMap};

use serde::Deserialize;

use crate::cdr::decode_borrowed;
use crate::error::RosError;
use crate::msg::{
    CameraInfo, CompressedImage, DisparityImage, Header, Image, MapMetaData, OccupancyGrid,
    Odometry, Point, PointCloud2, PointField, Pose, Quaternion, RegionOfInterest, Time,
};

/// The smallest disparity step Parallax's matchers give (1/8 px, as SVS).
pub const DELTA_D_PX: f32 = 0.125;
/// The frame of the terrain grids: the ground below the left camera, in REP-103 axes
/// (x forward, y left, z up), while the files keep the paper's map frame (x right, y
/// forward).
pub const GROUND_FRAME_ID: &str = "parallax_ground";
/// The frame of the fused map: the first frame's [`GROUND_FRAME_ID`], fixed in the world.
pub const MAP_FRAME_ID: &str = "parallax_map";

/// Fewest grey levels 16-bit data must keep in its top byte (as `parallax_image::load_gray`).
const MIN_LEVELS_FROM_16_BIT: u16 = 16;

/// An image message as 8-bit grey: mono8 as is, mono16 its top byte (as OpenCV's
/// `imread` and `load_gray`), colour as Rec. 601 luminance rounded as `cvtColor`.
/// `what` names the message in errors.
pub fn image_to_gray(msg: &Image, what: &str) -> Result<GrayImage, RosError> {
    let mut out = PxImage::new(0, 0, 0);
    raw_to_gray_into(
        &RawImage {
            width: msg.width,
            height: msg.height,
            encoding: &msg.encoding,
            is_bigendian: msg.is_bigendian,
            step: msg.step,
            data: &msg.data,
        },
        what,
        &mut out,
    )?;
    Ok(out)
}

/// An image message's fields, borrowed.
struct RawImage<'a> {
    width: u32,
    height: u32,
    encoding: &'a str,
    is_bigendian: u8,
    step: u32,
    data: &'a [u8],
}

/// A string field read without keeping it (a header's `frame_id`).
struct SkipStr;

impl<'de> Deserialize<'de> for SkipStr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = SkipStr;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a string")
            }
            fn visit_str<E: serde::de::Error>(self, _: &str) -> Result<SkipStr, E> {
                Ok(SkipStr)
            }
        }
        d.deserialize_str(V)
    }
}

/// A short string field (an encoding, a format) kept inline: CDR strings are not
/// borrowed, and a `String` would allocate per message. Longer ones keep their first
/// [`SHORT_STR`] bytes (an encoding that long is not one Parallax reads anyway).
struct ShortStr {
    bytes: [u8; SHORT_STR],
    len: usize,
}

const SHORT_STR: usize = 64;

impl ShortStr {
    fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..self.len]).unwrap_or("")
    }
}

impl<'de> Deserialize<'de> for ShortStr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = ShortStr;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a string")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ShortStr, E> {
                let mut end = v.len().min(SHORT_STR);
                while !v.is_char_boundary(end) {
                    end -= 1;
                }
                let mut bytes = [0; SHORT_STR];
                bytes[..end].copy_from_slice(&v.as_bytes()[..end]);
                Ok(ShortStr { bytes, len: end })
            }
        }
        d.deserialize_str(V)
    }
}

/// A header without its frame id.
#[derive(Deserialize)]
struct StampView {
    stamp: Time,
    #[allow(dead_code)] // read to get past it
    frame_id: SkipStr,
}

#[derive(Deserialize)]
struct ImageView<'a> {
    header: StampView,
    height: u32,
    width: u32,
    encoding: ShortStr,
    is_bigendian: u8,
    step: u32,
    #[serde(borrow)]
    data: &'a [u8],
}

#[derive(Deserialize)]
struct CompressedView<'a> {
    header: StampView,
    format: ShortStr,
    #[serde(borrow)]
    data: &'a [u8],
}

/// The header stamp of a message that starts with a `std_msgs/Header` (an image), read
/// from its CDR bytes without decoding the rest.
pub fn header_stamp(bytes: &[u8], what: &str) -> Result<Time, RosError> {
    #[derive(Deserialize)]
    struct StampOnly {
        header: StampView,
    }
    decode_borrowed::<StampOnly>(bytes, what).map(|m| m.header.stamp)
}

/// A `sensor_msgs/Image`'s CDR bytes as 8-bit grey in `out` (as [`image_to_gray`]),
/// reusing `out`'s pixels: the message is read in place, so a stream of images of one
/// size allocates nothing. Returns the header stamp.
pub fn image_bytes_to_gray_into(
    bytes: &[u8],
    what: &str,
    out: &mut GrayImage,
) -> Result<Time, RosError> {
    let m = decode_borrowed::<ImageView>(bytes, what)?;
    raw_to_gray_into(
        &RawImage {
            width: m.width,
            height: m.height,
            encoding: m.encoding.as_str(),
            is_bigendian: m.is_bigendian,
            step: m.step,
            data: m.data,
        },
        what,
        out,
    )?;
    Ok(m.header.stamp)
}

/// A `sensor_msgs/CompressedImage`'s CDR bytes as 8-bit grey in `out` (as
/// [`compressed_to_gray`]); the payload is read in place, the picture decoder makes its
/// own image (its allocations are the png / jpeg decoder's). Returns the header stamp.
pub fn compressed_bytes_to_gray_into(
    bytes: &[u8],
    what: &str,
    out: &mut GrayImage,
) -> Result<Time, RosError> {
    let m = decode_borrowed::<CompressedView>(bytes, what)?;
    *out = compressed_data_to_gray(m.format.as_str(), m.data, what)?;
    Ok(m.header.stamp)
}

fn raw_to_gray_into(msg: &RawImage<'_>, what: &str, out: &mut GrayImage) -> Result<(), RosError> {
    let bad = |problem: String| RosError::Image {
        what: what.to_string(),
        problem,
    };
    let (w, h) = (msg.width as usize, msg.height as usize);
    if w == 0 || h == 0 {
        return Err(bad(format!("empty image ({w}x{h})")));
    }
    let bytes_per_pixel = match msg.encoding {
        "mono8" | "8UC1" => 1,
        "mono16" | "16UC1" => 2,
        "rgb8" | "bgr8" => 3,
        "rgba8" | "bgra8" => 4,
        other => {
            return Err(RosError::Encoding {
                what: what.to_string(),
                encoding: other.to_string(),
            })
        }
    };
    let step = msg.step as usize;
    let row_bytes = w * bytes_per_pixel;
    if step < row_bytes {
        return Err(bad(format!(
            "step {step} is shorter than a row of {w} {} pixels ({row_bytes} bytes)",
            msg.encoding
        )));
    }
    let needed = step * (h - 1) + row_bytes;
    if msg.data.len() < needed {
        return Err(bad(format!(
            "{} bytes of data, {w}x{h} {} with step {step} needs {needed}",
            msg.data.len(),
            msg.encoding
        )));
    }
    let rows = (0..h).map(|y| &msg.data[y * step..y * step + row_bytes]);
    // the previous image's pixels, refilled
    let mut grey = std::mem::replace(out, PxImage::new(0, 0, 0)).into_vec();
    grey.clear();
    grey.reserve(w * h);
    match msg.encoding {
        "mono8" | "8UC1" => rows.for_each(|r| grey.extend_from_slice(r)),
        "mono16" | "16UC1" => {
            let big = msg.is_bigendian != 0;
            let mut max = 0u16;
            for r in rows {
                for p in r.chunks_exact(2) {
                    let v = if big {
                        u16::from_be_bytes([p[0], p[1]])
                    } else {
                        u16::from_le_bytes([p[0], p[1]])
                    };
                    max = max.max(v);
                    grey.push((v >> 8) as u8);
                }
            }
            let levels = (max >> 8) + 1;
            if max > 0 && levels < MIN_LEVELS_FROM_16_BIT {
                return Err(bad(format!(
                    "mono16 data reaches only {max} ({levels} levels in the top byte): scale 10/12-bit data to 16 bits"
                )));
            }
        }
        enc => {
            let (ri, bi) = if enc.starts_with("rgb") {
                (0, 2)
            } else {
                (2, 0)
            };
            for r in rows {
                for p in r.chunks_exact(bytes_per_pixel) {
                    grey.push(luma_601(p[ri], p[1], p[bi]));
                }
            }
        }
    }
    *out = PxImage::from_vec(w, h, grey).map_err(|e| bad(e.to_string()))?;
    Ok(())
}

/// A compressed image message (png or jpeg, including image_transport's
/// `mono8; png compressed` formats) as 8-bit grey, converted as `parallax_image::load_gray`
/// converts the same file.
pub fn compressed_to_gray(msg: &CompressedImage, what: &str) -> Result<GrayImage, RosError> {
    compressed_data_to_gray(&msg.format, &msg.data, what)
}

fn compressed_data_to_gray(format: &str, data: &[u8], what: &str) -> Result<GrayImage, RosError> {
    let known = ["png", "jpeg", "jpg"];
    let lower = |k: &&str| {
        format
            .as_bytes()
            .windows(k.len())
            .any(|w| w.eq_ignore_ascii_case(k.as_bytes()))
    };
    if !known.iter().any(lower) {
        return Err(RosError::Encoding {
            what: what.to_string(),
            encoding: format.to_string(),
        });
    }
    decode_gray(Path::new(what), data).map_err(|source| RosError::Decompress {
        what: what.to_string(),
        source,
    })
}

/// One CameraInfo's numbers for the calibration loader.
pub fn camera_info_numbers(msg: &CameraInfo) -> CameraInfoNumbers {
    CameraInfoNumbers {
        width: f64::from(msg.width),
        height: f64::from(msg.height),
        k: msg.k.to_vec(),
        distortion_model: msg.distortion_model.clone(),
        d: msg.d.clone(),
        r: msg.r.to_vec(),
        p: msg.p.to_vec(),
    }
}

/// The pair's calibration from its two CameraInfo messages (`names` say where they came
/// from in errors), by the same rules as a pair of `camera_info` YAML files; with
/// `rectified_only` the images are taken as rectified and only P is used. Binning and a
/// region of interest are not supported (an error says so).
pub fn stereo_calibration(
    left: &CameraInfo,
    right: &CameraInfo,
    names: [&str; 2],
    rectified_only: bool,
) -> Result<StereoCalibration, RosError> {
    for (msg, name) in [(left, names[0]), (right, names[1])] {
        let binned = msg.binning_x > 1 || msg.binning_y > 1;
        let roi = msg.roi.width != 0 && msg.roi.height != 0;
        let full_roi = msg.roi.width == msg.width && msg.roi.height == msg.height;
        if binned || (roi && !full_roi) {
            return Err(RosError::Invalid {
                what: name.to_string(),
                problem: "CameraInfo with binning or a region of interest is not supported".into(),
            });
        }
    }
    let numbers = [camera_info_numbers(left), camera_info_numbers(right)];
    Ok(calibration_from_camera_info(
        [Path::new(names[0]), Path::new(names[1])],
        [&numbers[0], &numbers[1]],
        rectified_only,
    )?)
}

/// The robot's pose of an odometry message (its base in the odometry frame, REP-103, as
/// the TUM pose files hold it), stamped by its header; `what` names it in errors.
pub fn odometry_pose(msg: &Odometry, what: &str) -> Result<RobotPose, RosError> {
    let p = msg.pose.pose;
    let q = p.orientation;
    RobotPose::new(
        msg.header.stamp.as_nanos() as f64 * 1e-9,
        [p.position.x, p.position.y, p.position.z],
        [q.x, q.y, q.z, q.w],
    )
    .map_err(|e| RosError::Invalid {
        what: what.to_string(),
        problem: format!("odometry pose: {e}"),
    })
}

/// The search range of a disparity message: the lowest and highest disparity the matcher
/// can give (its range, widened by the sub-pixel step's half pixel either side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisparityRange {
    pub min_px: f32,
    pub max_px: f32,
}

impl DisparityRange {
    /// The range of a search over `[min_disparity, min_disparity + count)`.
    pub fn of_search(min_disparity: i32, count: usize) -> Self {
        Self {
            min_px: min_disparity as f32 - 0.5,
            max_px: (i64::from(min_disparity) + count as i64 - 1) as f32 + 0.5,
        }
    }

    /// What an invalid pixel is written as: below `min_px`, as the message defines it.
    pub fn invalid_px(&self) -> f32 {
        self.min_px - 1.0
    }
}

/// A `stereo_msgs/DisparityImage` of `disparity` (pixels; non-finite = none, written as
/// [`DisparityRange::invalid_px`]), with the rectified pair's focal length and baseline.
/// `out` is reused: its buffers keep their capacity.
pub fn disparity_message_into(
    disparity: &GreyImageF32,
    geometry: &RectifiedGeometry,
    range: DisparityRange,
    header: &Header,
    out: &mut DisparityImage,
) {
    let (w, h) = (disparity.width(), disparity.height());
    out.header.clone_from(header);
    out.image.header.clone_from(header);
    out.image.width = w as u32;
    out.image.height = h as u32;
    out.image.encoding.clear();
    out.image.encoding.push_str("32FC1");
    out.image.is_bigendian = 0;
    out.image.step = (w * 4) as u32;
    out.image.data.clear();
    let invalid = range.invalid_px();
    for &d in disparity.data() {
        let v = if d.is_finite() { d } else { invalid };
        out.image.data.extend_from_slice(&v.to_le_bytes());
    }
    out.f = geometry.f_px as f32;
    out.t = geometry.baseline_m as f32;
    out.valid_window = RegionOfInterest {
        x_offset: 0,
        y_offset: 0,
        height: h as u32,
        width: w as u32,
        do_rectify: false,
    };
    out.min_disparity = range.min_px;
    out.max_disparity = range.max_px;
    out.delta_d = DELTA_D_PX;
}

type GreyImageF32 = PxImage<f32>;

/// An organised `sensor_msgs/PointCloud2` (height × width, x y z float32, little-endian)
/// of the disparity in the left optical frame (x right, y down, z forward): each pixel
/// with a disparity reprojected through the rectified geometry, NaN elsewhere. `out` is
/// reused.
pub fn points2_into(
    disparity: &GreyImageF32,
    geometry: &RectifiedGeometry,
    header: &Header,
    out: &mut PointCloud2,
) {
    let (w, h) = (disparity.width(), disparity.height());
    out.header.clone_from(header);
    out.height = h as u32;
    out.width = w as u32;
    if out.fields.len() != 3 {
        out.fields = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(i, name)| PointField {
                name: (*name).to_string(),
                offset: 4 * i as u32,
                datatype: crate::msg::POINT_FIELD_FLOAT32,
                count: 1,
            })
            .collect();
    }
    out.is_bigendian = false;
    out.point_step = 12;
    out.row_step = (12 * w) as u32;
    out.is_dense = false;
    out.data.clear();
    let g = geometry;
    for y in 0..h {
        let ry = (y as f64 - g.cy_px) / g.fy_px;
        for (x, &d) in disparity.row(y).iter().enumerate() {
            let p = match g.depth_m(f64::from(d)) {
                Some(z) => {
                    let rx = (x as f64 - g.cx_px) / g.f_px;
                    [(rx * z) as f32, (ry * z) as f32, z as f32]
                }
                None => [f32::NAN; 3],
            };
            for v in p {
                out.data.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
}

/// The occupancy of a cell: `round(100 · (1 − goodness))`, −1 unknown.
pub fn occupancy(class: CellClass, goodness: f32) -> i8 {
    if class == CellClass::Unknown || !goodness.is_finite() {
        return -1;
    }
    (100.0 * (1.0 - goodness.clamp(0.0, 1.0))).round() as i8
}

/// A terrain map as a `nav_msgs/OccupancyGrid` in a ground frame with REP-103 axes (x
/// forward, y left): its columns run forward (the map's rows, near to far), its rows to the left
/// (the map's columns, right to left), and `info.origin` is the near-right corner.
/// `header.frame_id` is `frame_id` ([`GROUND_FRAME_ID`] for a frame's map, [`MAP_FRAME_ID`]
/// for the fused one). `out` is reused.
pub fn occupancy_grid_into(map: &TerrainMap, stamp: Time, frame_id: &str, out: &mut OccupancyGrid) {
    let g = map.geometry();
    out.header.stamp = stamp;
    out.header.frame_id.clear();
    out.header.frame_id.push_str(frame_id);
    out.info = MapMetaData {
        map_load_time: stamp,
        resolution: g.cell_m,
        width: g.rows as u32,
        height: g.cols as u32,
        origin: Pose {
            position: Point {
                x: f64::from(g.y_min_m),
                y: -f64::from(g.x_min_m + g.cell_m * g.cols as f32),
                z: 0.0,
            },
            orientation: Quaternion::default(),
        },
    };
    let goodness = map.layer(Layer::Goodness);
    let classes = map.classes();
    out.data.clear();
    // ROS row j (to the left) = map column cols-1-j; ROS column i (forward) = map row rows-1-i
    for j in 0..g.cols {
        let col = g.cols - 1 - j;
        for i in 0..g.rows {
            let idx = (g.rows - 1 - i) * g.cols + col;
            out.data.push(occupancy(classes[idx], goodness[idx]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(encoding: &str, width: u32, step: u32, data: Vec<u8>) -> Image {
        Image {
            height: 1,
            width,
            encoding: encoding.into(),
            step,
            data,
            ..Image::default()
        }
    }

    #[test]
    fn every_raw_encoding_becomes_the_same_grey() {
        // two pixels: grey 10 and 200
        let cases = [
            msg("mono8", 2, 4, vec![10, 200, 99, 99]), // padded rows
            msg("mono16", 2, 4, vec![0, 10, 0, 200]),  // little-endian, top byte kept
            msg("rgb8", 2, 6, vec![10, 10, 10, 200, 200, 200]),
            msg("bgr8", 2, 6, vec![10, 10, 10, 200, 200, 200]),
            msg("rgba8", 2, 8, vec![10, 10, 10, 0, 200, 200, 200, 0]),
            msg("bgra8", 2, 8, vec![10, 10, 10, 0, 200, 200, 200, 0]),
        ];
        for m in cases {
            let g = image_to_gray(&m, "t").unwrap();
            assert_eq!(g.data(), [10, 200], "{}", m.encoding);
        }
        // red and blue are not swapped: pure blue in bgr8 is luma_601(0, 0, 255)
        let blue = msg("bgr8", 1, 3, vec![255, 0, 0]);
        assert_eq!(
            image_to_gray(&blue, "t").unwrap().data(),
            [luma_601(0, 0, 255)]
        );
        let mut be = msg("mono16", 1, 2, vec![200, 0]);
        be.is_bigendian = 1;
        assert_eq!(image_to_gray(&be, "t").unwrap().data(), [200]);
    }

    #[test]
    fn short_data_a_short_step_and_unknown_encodings_are_errors_naming_the_topic() {
        for (m, needle) in [
            (msg("mono8", 4, 4, vec![1, 2]), "bytes of data"),
            (msg("rgb8", 2, 3, vec![0; 6]), "step 3"),
            (msg("yuv422", 2, 4, vec![0; 4]), "yuv422"),
            (msg("mono16", 1, 2, vec![5, 0]), "levels"),
        ] {
            let e = image_to_gray(&m, "/cam/left").unwrap_err().to_string();
            assert!(e.contains("/cam/left") && e.contains(needle), "{e}");
        }
        let c = CompressedImage {
            format: "h264".into(),
            ..CompressedImage::default()
        };
        assert!(compressed_to_gray(&c, "x").is_err());
    }

    #[test]
    fn occupancy_is_100_minus_goodness_and_unknown_is_minus_1() {
        assert_eq!(occupancy(CellClass::Safe, 1.0), 0);
        assert_eq!(occupancy(CellClass::Unsafe, 0.0), 100);
        assert_eq!(occupancy(CellClass::SomewhatSafe, 0.634), 37);
        assert_eq!(occupancy(CellClass::Unknown, 0.5), -1);
        assert_eq!(occupancy(CellClass::Safe, f32::NAN), -1);
    }

    #[test]
    fn the_grid_is_in_rep_103_axes_forward_x_and_left_y() {
        use parallax_terrain::{TerrainMapper, TerrainParams};
        // flat ground seen only to the right (map x in 0.5..1.5 m) and 2..4 m ahead
        let mut points = Vec::new();
        for i in 0..50 {
            for k in 0..100 {
                points.push([0.5 + i as f32 * 0.02, 2.0 + k as f32 * 0.02, 0.0]);
            }
        }
        let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
        let map = mapper.map(&points);
        let mut grid = OccupancyGrid::default();
        occupancy_grid_into(map, Time::default(), GROUND_FRAME_ID, &mut grid);
        let info = grid.info;
        assert_eq!(grid.data.len(), (info.width * info.height) as usize);
        let res = f64::from(info.resolution);
        let mut known = 0;
        for (n, &v) in grid.data.iter().enumerate() {
            if v < 0 {
                continue;
            }
            known += 1;
            let (i, j) = (n % info.width as usize, n / info.width as usize);
            let x = info.origin.position.x + (i as f64 + 0.5) * res; // forward
            let y = info.origin.position.y + (j as f64 + 0.5) * res; // left
            assert!((2.0 - res..=4.0 + res).contains(&x), "forward {x}");
            assert!((-1.5 - res..=-0.5 + res).contains(&y), "left {y}");
        }
        assert!(known > 20, "{known} known cells");
    }
}
