//! rosbag2's `metadata.yaml`: the few keys a reader needs (storage, files, topics), and the
//! file a writer leaves (version 8, as the `rosbags` library writes it).

use std::path::Path;

use yaml_rust2::{Yaml, YamlLoader};

use super::reader::TopicInfo;
use crate::error::RosError;

pub(crate) const METADATA_FILE: &str = "metadata.yaml";

/// What a reader takes from `metadata.yaml`.
pub(crate) struct BagMetadata {
    pub files: Vec<String>,
    pub topics: Vec<TopicInfo>,
}

pub(crate) fn read(path: &Path) -> Result<BagMetadata, RosError> {
    let bad = |problem: String| RosError::Bag {
        path: path.to_path_buf(),
        problem,
    };
    let text = std::fs::read_to_string(path).map_err(|source| RosError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let docs = YamlLoader::load_from_str(&text).map_err(|e| bad(format!("not YAML: {e}")))?;
    let info = docs
        .first()
        .map(|d| &d["rosbag2_bagfile_information"])
        .filter(|i| !i.is_badvalue())
        .ok_or_else(|| {
            bad("no `rosbag2_bagfile_information` (not a rosbag2 metadata file)".into())
        })?;
    let storage = info["storage_identifier"].as_str().unwrap_or("");
    if storage != "mcap" {
        return Err(bad(format!(
            "storage `{storage}`: only MCAP bags are read (`ros2 bag convert` turns an sqlite3 bag into MCAP)"
        )));
    }
    let mode = info["compression_mode"].as_str().unwrap_or("");
    if !(mode.is_empty() || mode.eq_ignore_ascii_case("none")) {
        return Err(bad(format!(
            "compression mode `{mode}`: whole-file compressed bags are not read (MCAP's own chunk compression is)"
        )));
    }
    let files: Vec<String> = info["relative_file_paths"]
        .as_vec()
        .ok_or_else(|| bad("no `relative_file_paths` list".into()))?
        .iter()
        .map(|f| f.as_str().map(str::to_string))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("`relative_file_paths` holds a non-string".into()))?;
    if files.is_empty() {
        return Err(bad("`relative_file_paths` is empty".into()));
    }
    let mut topics = Vec::new();
    for t in info["topics_with_message_count"]
        .as_vec()
        .map(Vec::as_slice)
        .unwrap_or_default()
    {
        let m = &t["topic_metadata"];
        let (Some(name), Some(type_name)) = (m["name"].as_str(), m["type"].as_str()) else {
            return Err(bad("a topic without `name` or `type`".into()));
        };
        topics.push(TopicInfo {
            name: name.to_string(),
            type_name: type_name.to_string(),
            message_count: count(&t["message_count"]),
        });
    }
    Ok(BagMetadata { files, topics })
}

fn count(y: &Yaml) -> Option<u64> {
    y.as_i64().and_then(|v| u64::try_from(v).ok())
}

/// One topic of the file a writer leaves.
pub(crate) struct WrittenTopic<'a> {
    pub name: &'a str,
    pub type_name: &'a str,
    pub message_count: u64,
}

/// The `metadata.yaml` of a one-file MCAP bag.
pub(crate) fn render(
    file_name: &str,
    start_ns: u64,
    duration_ns: u64,
    topics: &[WrittenTopic<'_>],
) -> String {
    let total: u64 = topics.iter().map(|t| t.message_count).sum();
    let mut out = String::new();
    out.push_str("rosbag2_bagfile_information:\n");
    out.push_str("  version: 8\n");
    out.push_str("  storage_identifier: mcap\n");
    out.push_str(&format!(
        "  relative_file_paths:\n  - {}\n",
        quote(file_name)
    ));
    out.push_str(&format!("  duration:\n    nanoseconds: {duration_ns}\n"));
    out.push_str(&format!(
        "  starting_time:\n    nanoseconds_since_epoch: {start_ns}\n"
    ));
    out.push_str(&format!("  message_count: {total}\n"));
    out.push_str("  topics_with_message_count:\n");
    for t in topics {
        out.push_str(&format!(
            "  - topic_metadata:\n      name: {}\n      type: {}\n      serialization_format: cdr\n      offered_qos_profiles: ''\n      type_description_hash: ''\n    message_count: {}\n",
            quote(t.name),
            quote(t.type_name),
            t.message_count
        ));
    }
    out.push_str("  compression_format: ''\n  compression_mode: ''\n");
    out.push_str(&format!(
        "  files:\n  - path: {}\n    starting_time:\n      nanoseconds_since_epoch: {start_ns}\n    duration:\n      nanoseconds: {duration_ns}\n    message_count: {total}\n",
        quote(file_name)
    ));
    out.push_str("  custom_data: {}\n  ros_distro: ''\n");
    out
}

/// A YAML single-quoted scalar.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rendered_file_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(METADATA_FILE);
        let topics = [WrittenTopic {
            name: "/stereo/disparity",
            type_name: "stereo_msgs/msg/DisparityImage",
            message_count: 3,
        }];
        std::fs::write(&path, render("out_0.mcap", 5, 10, &topics)).unwrap();
        let m = read(&path).unwrap();
        assert_eq!(m.files, ["out_0.mcap"]);
        assert_eq!(m.topics.len(), 1);
        assert_eq!(m.topics[0].name, "/stereo/disparity");
        assert_eq!(m.topics[0].message_count, Some(3));
    }
}
