//! ROS 2 names from Parallax's topic strings (`/stereo/left/image_raw`).

use ros2_client::Name;

use crate::error::Ros2Error;

/// The [`Name`] of an absolute topic (a relative one is taken from the root).
pub fn topic_name(topic: &str) -> Result<Name, Ros2Error> {
    let bad = |problem: String| Ros2Error::Name {
        name: topic.to_string(),
        problem,
    };
    let t = topic.trim_end_matches('/');
    let t = t.strip_prefix('/').unwrap_or(t);
    let (ns, base) = match t.rsplit_once('/') {
        Some((ns, base)) => (format!("/{ns}"), base),
        None => ("/".to_string(), t),
    };
    Name::new(&ns, base).map_err(|e| bad(format!("{e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_split_into_namespace_and_base() {
        for t in [
            "/stereo/left/image_raw",
            "stereo/disparity",
            "/terrain/grid",
            "/odom",
        ] {
            let n = topic_name(t).unwrap();
            let want = format!("/{}", t.trim_start_matches('/'));
            assert_eq!(n.to_string(), want);
        }
        assert!(topic_name("/stereo/left/9bad").is_err());
        assert!(topic_name("").is_err());
    }
}
