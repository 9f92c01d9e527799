//! Typed errors of the ROS 2 node; each names the topic or setting it is about.

#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// A topic or node name that ROS 2 does not accept.
    #[error("`{name}` is not a ROS 2 name: {problem}")]
    Name { name: String, problem: String },
    /// The DDS participant, a node, a topic, a publisher or a subscription could not be
    /// made.
    #[error("{what}: {problem}")]
    Create { what: String, problem: String },
    #[error("polling the subscriptions: {0}")]
    Poll(#[source] std::io::Error),
}
