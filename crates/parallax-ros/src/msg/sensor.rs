//! `sensor_msgs`: images (raw and compressed), camera info, point clouds.

use serde::{Deserialize, Serialize};

use super::{concatenated, text, Header, RosMessage, DEP_HEADER};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Image {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

impl RosMessage for Image {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/Image";
    fn definition() -> String {
        concatenated(text::IMAGE, &DEP_HEADER)
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    /// `png`, `jpeg`, or image_transport's `mono8; png compressed` style.
    pub format: String,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

impl RosMessage for CompressedImage {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/CompressedImage";
    fn definition() -> String {
        concatenated(text::COMPRESSED_IMAGE, &DEP_HEADER)
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RegionOfInterest {
    pub x_offset: u32,
    pub y_offset: u32,
    pub height: u32,
    pub width: u32,
    pub do_rectify: bool,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    pub roi: RegionOfInterest,
}

impl CameraInfo {
    /// Whether `other` describes the same camera: every field but the header (a stream's
    /// CameraInfos differ only in their stamps while the calibration holds).
    pub fn same_camera(&self, other: &CameraInfo) -> bool {
        self.width == other.width
            && self.height == other.height
            && self.distortion_model == other.distortion_model
            && self.d == other.d
            && self.k == other.k
            && self.r == other.r
            && self.p == other.p
            && self.binning_x == other.binning_x
            && self.binning_y == other.binning_y
            && self.roi == other.roi
    }
}

impl RosMessage for CameraInfo {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/CameraInfo";
    fn definition() -> String {
        let mut deps = DEP_HEADER.to_vec();
        deps.push(("sensor_msgs/RegionOfInterest", text::ROI));
        concatenated(text::CAMERA_INFO, &deps)
    }
}

/// `PointField.datatype` of a float32.
pub const POINT_FIELD_FLOAT32: u8 = 7;

#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointCloud2 {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
    pub is_dense: bool,
}

impl RosMessage for PointCloud2 {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/PointCloud2";
    fn definition() -> String {
        let mut deps = DEP_HEADER.to_vec();
        deps.push(("sensor_msgs/PointField", text::POINT_FIELD));
        concatenated(text::POINT_CLOUD2, &deps)
    }
}
