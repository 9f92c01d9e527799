//! `stereo_msgs/DisparityImage`.

use serde::{Deserialize, Serialize};

use super::sensor::{Image, RegionOfInterest};
use super::{concatenated, text, Header, RosMessage, DEP_HEADER};

/// A disparity map (`image`: 32FC1, pixels) with the pair's focal length `f` (px) and
/// baseline `t` (m); pixels below `min_disparity` are invalid (the message's own rule),
/// `delta_d` is the smallest step of disparity.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DisparityImage {
    pub header: Header,
    pub image: Image,
    pub f: f32,
    pub t: f32,
    pub valid_window: RegionOfInterest,
    pub min_disparity: f32,
    pub max_disparity: f32,
    pub delta_d: f32,
}

impl RosMessage for DisparityImage {
    const TYPE_NAME: &'static str = "stereo_msgs/msg/DisparityImage";
    fn definition() -> String {
        let mut deps = DEP_HEADER.to_vec();
        deps.insert(1, ("sensor_msgs/Image", text::IMAGE));
        deps.push(("sensor_msgs/RegionOfInterest", text::ROI));
        concatenated(text::DISPARITY_IMAGE, &deps)
    }
}
