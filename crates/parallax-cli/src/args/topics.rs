//! `--namespace` and the four stereo topic overrides of `run --bag` and `ros2`.

use parallax_pipeline::BagTopics;

/// `--namespace`'s default.
pub const DEFAULT_NAMESPACE: &str = "/stereo";

/// The stereo topics: NS/{left,right}/image_raw and NS/{left,right}/camera_info unless
/// overridden one by one.
#[derive(clap::Args, Clone, Debug)]
pub struct TopicArgs {
    /// The namespace of the stereo topics (NS/left/image_raw, NS/right/image_raw,
    /// NS/left/camera_info, NS/right/camera_info) and of the outputs NS/disparity and
    /// NS/points2.
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// The left image topic (default NS/left/image_raw).
    #[arg(long)]
    pub left_topic: Option<String>,
    /// The right image topic (default NS/right/image_raw).
    #[arg(long)]
    pub right_topic: Option<String>,
    /// The left CameraInfo topic (default NS/left/camera_info).
    #[arg(long)]
    pub left_info_topic: Option<String>,
    /// The right CameraInfo topic (default NS/right/camera_info).
    #[arg(long)]
    pub right_info_topic: Option<String>,
}

impl TopicArgs {
    /// The topics: each override, else the namespace's default with `image_default`
    /// applied to the two image topics' names (e.g. image_rect, /compressed).
    pub fn topics(&self, image_default: impl Fn(String) -> String) -> anyhow::Result<BagTopics> {
        anyhow::ensure!(
            self.namespace.starts_with('/') || self.namespace.is_empty(),
            "--namespace must start with / (a ROS namespace such as /stereo), got `{}`",
            self.namespace
        );
        let defaults = BagTopics::in_namespace(&self.namespace);
        Ok(BagTopics {
            left: self
                .left_topic
                .clone()
                .unwrap_or_else(|| image_default(defaults.left)),
            right: self
                .right_topic
                .clone()
                .unwrap_or_else(|| image_default(defaults.right)),
            left_info: self.left_info_topic.clone().unwrap_or(defaults.left_info),
            right_info: self.right_info_topic.clone().unwrap_or(defaults.right_info),
        })
    }
}
