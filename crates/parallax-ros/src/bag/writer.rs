//! Writing a bag: a rosbag2 folder (`metadata.yaml` + one zstd-chunked `.mcap`, profile
//! `ros2`, each type's full `.msg` definition as its schema, encoding `ros2msg`) built in a
//! hidden sibling folder and renamed into place by [`BagWriter::finish`]; a writer dropped
//! unfinished removes it, so a failure leaves no half bag under the final name.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;

use super::metadata::{self, WrittenTopic, METADATA_FILE};
use crate::cdr::encode_into;
use crate::error::RosError;
use crate::msg::RosMessage;

/// A topic added to a [`BagWriter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicId(usize);

struct Topic {
    name: String,
    type_name: &'static str,
    channel: u16,
    count: u64,
    sequence: u32,
}

pub struct BagWriter {
    path: PathBuf,
    temporary: PathBuf,
    file_name: String,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: Vec<Topic>,
    buffer: Vec<u8>,
    first_ns: u64,
    last_ns: u64,
}

impl BagWriter {
    /// Starts a bag folder to be made `path` (an existing bag there is replaced when this
    /// one is finished; any other existing file or folder is an error).
    pub fn create(path: &Path) -> Result<Self, RosError> {
        let bad = |problem: String| RosError::Bag {
            path: path.to_path_buf(),
            problem,
        };
        if path.exists() && !(path.is_dir() && path.join(METADATA_FILE).is_file()) {
            return Err(bad(
                "exists and is not a bag folder (a bag is written as a new folder)".into(),
            ));
        }
        let stem = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "..")
            .ok_or_else(|| bad("needs a folder name".into()))?;
        let temporary = parallax_image::atomic::temporary_sibling(path);
        let io = |source| RosError::Io {
            path: temporary.clone(),
            source,
        };
        if temporary.exists() {
            std::fs::remove_dir_all(&temporary).map_err(io)?;
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|source| RosError::Io {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        std::fs::create_dir(&temporary).map_err(io)?;
        let file_name = format!("{stem}_0.mcap");
        let file = File::create(temporary.join(&file_name)).map_err(io)?;
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("parallax ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|source| RosError::Mcap {
                path: temporary.join(&file_name),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            temporary,
            file_name,
            mcap: Some(mcap),
            topics: Vec::new(),
            buffer: Vec::new(),
            first_ns: u64::MAX,
            last_ns: 0,
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> RosError {
        RosError::Mcap {
            path: self.temporary.join(&self.file_name),
            source,
        }
    }

    /// Adds topic `name` carrying `T` (its schema added once per type).
    pub fn add_topic<T: RosMessage>(&mut self, name: &str) -> Result<TopicId, RosError> {
        let Some(mcap) = self.mcap.as_mut() else {
            return Err(self.finished());
        };
        let added = mcap
            .add_schema(T::TYPE_NAME, "ros2msg", T::definition().as_bytes())
            .and_then(|schema| mcap.add_channel(schema, name, "cdr", &BTreeMap::new()));
        let channel = added.map_err(|e| self.mcap_err(e))?;
        self.topics.push(Topic {
            name: name.to_string(),
            type_name: T::TYPE_NAME,
            channel,
            count: 0,
            sequence: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes `message` on `topic` at `log_time_ns` (its encoding buffer is reused).
    pub fn write<T: RosMessage>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), RosError> {
        let Some(t) = self.topics.get_mut(topic.0) else {
            return Err(RosError::Bag {
                path: self.path.clone(),
                problem: format!("no topic {}", topic.0),
            });
        };
        if t.type_name != T::TYPE_NAME {
            return Err(RosError::Bag {
                path: self.path.clone(),
                problem: format!(
                    "topic {} carries {}, not {}",
                    t.name,
                    t.type_name,
                    T::TYPE_NAME
                ),
            });
        }
        encode_into(message, &mut self.buffer)?;
        let header = MessageHeader {
            channel_id: t.channel,
            sequence: t.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        t.sequence = t.sequence.wrapping_add(1);
        t.count += 1;
        self.first_ns = self.first_ns.min(log_time_ns);
        self.last_ns = self.last_ns.max(log_time_ns);
        let Some(mcap) = self.mcap.as_mut() else {
            return Err(self.finished());
        };
        let written = mcap.write_to_known_channel(&header, &self.buffer);
        written.map_err(|e| self.mcap_err(e))
    }

    /// Messages written on `topic` so far.
    pub fn count(&self, topic: TopicId) -> u64 {
        self.topics.get(topic.0).map_or(0, |t| t.count)
    }

    fn finished(&self) -> RosError {
        RosError::Bag {
            path: self.path.clone(),
            problem: "the bag is already finished".into(),
        }
    }

    /// Completes the MCAP file and `metadata.yaml`, then moves the folder to its final
    /// name (replacing an earlier bag there). Returns the bag's path.
    pub fn finish(mut self) -> Result<PathBuf, RosError> {
        let Some(mut mcap) = self.mcap.take() else {
            return Err(self.finished());
        };
        mcap.finish().map_err(|e| self.mcap_err(e))?;
        let file_path = self.temporary.join(&self.file_name);
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RosError::Io { path, source }
        };
        mcap.into_inner()
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .map_err(io(&file_path))?;
        let start = if self.first_ns == u64::MAX {
            0
        } else {
            self.first_ns
        };
        let topics: Vec<WrittenTopic<'_>> = self
            .topics
            .iter()
            .map(|t| WrittenTopic {
                name: &t.name,
                type_name: t.type_name,
                message_count: t.count,
            })
            .collect();
        let text = metadata::render(
            &self.file_name,
            start,
            self.last_ns.saturating_sub(start),
            &topics,
        );
        let meta = self.temporary.join(METADATA_FILE);
        std::fs::write(&meta, text).map_err(io(&meta))?;
        if self.path.is_dir() {
            std::fs::remove_dir_all(&self.path).map_err(io(&self.path))?;
        }
        std::fs::rename(&self.temporary, &self.path).map_err(io(&self.path))?;
        Ok(self.path.clone())
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.temporary.exists() {
            // an unfinished bag: nothing of it stays
            self.mcap.take();
            let _ = std::fs::remove_dir_all(&self.temporary);
        }
    }
}
