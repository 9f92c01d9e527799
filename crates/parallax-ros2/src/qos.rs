//! The node's QoS choices.

use std::time::Duration;

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// How the node subscribes and publishes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QosChoice {
    /// As `stereo_image_proc` (the default): subscriptions with ROS 2's sensor-data
    /// profile (best effort, keep last 5, volatile), which match best-effort and reliable
    /// cameras alike; publishers with ROS 2's default profile (reliable, keep last 10,
    /// volatile), which best-effort and reliable subscribers both take.
    #[default]
    SensorData,
    /// Reliable everywhere (keep last 10, volatile): every input message is repaired when
    /// lost, but only reliable publishers are matched.
    Reliable,
}

impl QosChoice {
    pub fn subscription(self) -> QosProfile {
        match self {
            QosChoice::SensorData => QosProfile::subscription_default()
                .reliability_best_effort()
                .durability(Durability::Volatile)
                .history(History::KeepLast { depth: 5 }),
            QosChoice::Reliable => reliable(),
        }
    }

    pub fn publisher(self) -> QosProfile {
        reliable()
    }
}

/// ROS 2's default profile; a full writer history waits up to 100 ms for acknowledgements.
fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_millis(100)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}
