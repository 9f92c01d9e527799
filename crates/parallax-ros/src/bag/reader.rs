//! Reading a bag: its topics (from `metadata.yaml`, or a lone `.mcap`'s summary section),
//! then its messages streamed file by file (memory bounded by the largest chunk, not the
//! bag), each a CDR payload with its topic, type and log time.

use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::read::ChannelAccumulator;
use mcap::records::{op, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use super::metadata::{self, METADATA_FILE};
use crate::error::RosError;

/// One topic of a bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicInfo {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    pub message_count: Option<u64>,
}

/// An opened bag: its MCAP files and topics.
pub struct BagReader {
    /// The path the user gave (a folder or a `.mcap` file), for messages.
    pub path: PathBuf,
    files: Vec<PathBuf>,
    topics: Vec<TopicInfo>,
}

/// One message: the raw CDR bytes and where they came from.
#[derive(Clone, Debug)]
pub struct BagMessage {
    pub topic: Arc<str>,
    pub type_name: Arc<str>,
    pub log_time_ns: u64,
    /// The message's index in the bag (file order, from 0), for error messages.
    pub index: u64,
    /// The CDR payload (encapsulation header included).
    pub data: Vec<u8>,
}

impl Default for BagMessage {
    /// An empty message, to be filled by [`BagMessages::next_into`].
    fn default() -> Self {
        Self {
            topic: Arc::from(""),
            type_name: Arc::from(""),
            log_time_ns: 0,
            index: 0,
            data: Vec::new(),
        }
    }
}

impl BagReader {
    /// Opens a rosbag2 folder (`metadata.yaml` with MCAP files) or one `.mcap` file.
    pub fn open(path: &Path) -> Result<Self, RosError> {
        let bad = |problem: String| RosError::Bag {
            path: path.to_path_buf(),
            problem,
        };
        if path.is_dir() {
            let meta_path = path.join(METADATA_FILE);
            if !meta_path.is_file() {
                return Err(bad(format!(
                    "a folder without {METADATA_FILE} (not a rosbag2 bag)"
                )));
            }
            let meta = metadata::read(&meta_path)?;
            let files: Vec<PathBuf> = meta.files.iter().map(|f| path.join(f)).collect();
            if let Some(missing) = files.iter().find(|f| !f.is_file()) {
                return Err(bad(format!(
                    "{METADATA_FILE} lists {}, which is not there",
                    missing.display()
                )));
            }
            let topics = if meta.topics.is_empty() {
                summary_topics(&files)?
            } else {
                meta.topics
            };
            return Ok(Self {
                path: path.to_path_buf(),
                files,
                topics,
            });
        }
        if !path.is_file() {
            return Err(RosError::Io {
                path: path.to_path_buf(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such bag"),
            });
        }
        let files = vec![path.to_path_buf()];
        let topics = summary_topics(&files)?;
        Ok(Self {
            path: path.to_path_buf(),
            files,
            topics,
        })
    }

    /// The bag's topics, as its metadata (or summary) lists them.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// The topic named `name`, if the bag has it.
    pub fn topic(&self, name: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.name == name)
    }

    /// `name (type, N messages)` for every topic, for error messages.
    pub fn topic_list(&self) -> String {
        if self.topics.is_empty() {
            return "no topics".into();
        }
        self.topics
            .iter()
            .map(|t| match t.message_count {
                Some(n) => format!("{} ({}, {n} messages)", t.name, t.type_name),
                None => format!("{} ({})", t.name, t.type_name),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every message, file by file in file order. A truncated or corrupt file ends the
    /// stream with an error naming the file and the messages read before it.
    pub fn messages(&self) -> BagMessages {
        BagMessages {
            files: self.files.clone(),
            next_file: 0,
            current: None,
            index: 0,
            failed: false,
            channels: Vec::new(),
        }
    }
}

/// The topics of the files' summary sections; a file without one is scanned for its
/// channels.
fn summary_topics(files: &[PathBuf]) -> Result<Vec<TopicInfo>, RosError> {
    let mut topics: Vec<TopicInfo> = Vec::new();
    for file in files {
        // a file cut short has no summary (nor footer): its channels are scanned instead
        let summary = read_summary(file).ok().flatten();
        let mut found: Vec<TopicInfo> = match summary {
            Some(s) => {
                let mut channels: Vec<_> = s.channels.values().cloned().collect();
                channels.sort_by_key(|c| c.id);
                channels
                    .iter()
                    .map(|c| TopicInfo {
                        name: c.topic.clone(),
                        type_name: c
                            .schema
                            .as_ref()
                            .map_or_else(String::new, |s| s.name.clone()),
                        message_count: s
                            .stats
                            .as_ref()
                            .and_then(|st| st.channel_message_counts.get(&c.id).copied()),
                    })
                    .collect()
            }
            None => scan_topics(file)?,
        };
        for t in found.drain(..) {
            match topics.iter_mut().find(|k| k.name == t.name) {
                Some(k) => {
                    k.message_count = k.message_count.zip(t.message_count).map(|(a, b)| a + b)
                }
                None => topics.push(t),
            }
        }
    }
    Ok(topics)
}

/// A record (or a chunk's decompressed content) may be at most this long, or the file's
/// length when that is larger: a corrupt length field must not make the reader allocate
/// what no bag holds (the mcap crate allocates the stated length before reading).
pub const MIN_RECORD_LENGTH_LIMIT: usize = 256 << 20;

fn record_length_limit(file_size: u64) -> usize {
    usize::try_from(file_size)
        .unwrap_or(usize::MAX)
        .max(MIN_RECORD_LENGTH_LIMIT)
}

fn read_summary(path: &Path) -> Result<Option<mcap::Summary>, RosError> {
    let io = |source| RosError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mcap_err = |source| RosError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let mut file = File::open(path).map_err(io)?;
    // records' lengths are untrusted: bound them by the file (the mcap crate allocates a
    // record's stated length before reading it)
    let file_size = file.metadata().map_err(io)?.len();
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(file_size)
            .with_record_length_limit(record_length_limit(file_size)),
    );
    while let Some(event) = reader.next_event() {
        match event.map_err(mcap_err)? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = file.read(reader.insert(need)).map_err(io)?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).map_err(io)?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

/// The channels of a file without a summary (read to the end, or to the first error: the
/// messages then report it), their counts unknown.
fn scan_topics(path: &Path) -> Result<Vec<TopicInfo>, RosError> {
    let mut topics: Vec<TopicInfo> = Vec::new();
    let mut messages = BagMessages {
        files: vec![path.to_path_buf()],
        next_file: 0,
        current: None,
        index: 0,
        failed: false,
        channels: Vec::new(),
    };
    for m in &mut messages {
        let Ok(m) = m else {
            break;
        };
        if !topics.iter().any(|t| *t.name == *m.topic) {
            topics.push(TopicInfo {
                name: m.topic.to_string(),
                type_name: m.type_name.to_string(),
                message_count: None,
            });
        }
    }
    if let Err(e) = File::open(path) {
        return Err(RosError::Io {
            path: path.to_path_buf(),
            source: e,
        });
    }
    Ok(topics)
}

/// One MCAP file being read: the bytes in, its schemas and channels so far.
struct FileReader {
    path: PathBuf,
    file: BufReader<File>,
    reader: LinearReader,
    channels: ChannelAccumulator<'static>,
    /// Past the data end record: the summary's records follow, no more messages.
    past_data_end: bool,
}

/// The messages of a bag, in file order.
pub struct BagMessages {
    files: Vec<PathBuf>,
    next_file: usize,
    current: Option<FileReader>,
    index: u64,
    failed: bool,
    /// Channel id, topic and type of the channels seen.
    channels: Vec<(u16, Arc<str>, Arc<str>)>,
}

impl BagMessages {
    /// The channel's topic and type names, shared by its messages (made once per channel).
    fn names(&mut self, channel: &mcap::Channel<'_>) -> (Arc<str>, Arc<str>) {
        if let Some((_, t, n)) = self
            .channels
            .iter()
            .find(|(id, t, _)| *id == channel.id && **t == *channel.topic)
        {
            return (t.clone(), n.clone());
        }
        let type_name: Arc<str> = channel
            .schema
            .as_ref()
            .map_or_else(|| Arc::from(""), |s| Arc::from(s.name.as_str()));
        let topic: Arc<str> = Arc::from(channel.topic.as_str());
        self.channels
            .push((channel.id, topic.clone(), type_name.clone()));
        (topic, type_name)
    }

    /// The next message into `out`, reusing its buffer: its payload is copied from the
    /// reader's own (reused) buffer into `out.data`, so a stream of messages no larger than
    /// the ones before allocates nothing. `None` at the end; after an error, `None`.
    pub fn next_into(&mut self, out: &mut BagMessage) -> Option<Result<(), RosError>> {
        if self.failed {
            return None;
        }
        loop {
            if self.current.is_none() {
                let path = self.files.get(self.next_file)?.clone();
                self.next_file += 1;
                match File::open(&path) {
                    Ok(f) => {
                        let file_size = f.metadata().map(|m| m.len()).unwrap_or(0);
                        let options = LinearReaderOptions::default()
                            .with_record_length_limit(record_length_limit(file_size))
                            .with_emit_chunks(false);
                        self.current = Some(FileReader {
                            path,
                            file: BufReader::new(f),
                            reader: LinearReader::new_with_options(options),
                            channels: ChannelAccumulator::default(),
                            past_data_end: false,
                        });
                    }
                    Err(source) => {
                        self.failed = true;
                        return Some(Err(RosError::Io { path, source }));
                    }
                }
            }
            let current = self.current.as_mut()?;
            match next_message(current, &mut out.data) {
                Ok(None) => self.current = None,
                Err(source) => {
                    let path = current.path.clone();
                    self.failed = true;
                    return Some(Err(RosError::Bag {
                        path,
                        problem: format!(
                            "corrupt or truncated after {} messages: {source}",
                            self.index
                        ),
                    }));
                }
                Ok(Some((channel, log_time_ns))) => {
                    let index = self.index;
                    self.index += 1;
                    let (topic, type_name) = self.names(&channel);
                    out.topic = topic;
                    out.type_name = type_name;
                    out.log_time_ns = log_time_ns;
                    out.index = index;
                    return Some(Ok(()));
                }
            }
        }
    }
}

/// The file's next message: its payload copied into `data`, its channel and log time;
/// `None` at the end of the file. The checks are `mcap::sans_io::MessageReader`'s (schema
/// and channel ids, redefinitions, a message of an unknown channel), which copies every
/// payload into a new buffer; this reads the same records into the caller's buffer.
fn next_message(
    f: &mut FileReader,
    data: &mut Vec<u8>,
) -> mcap::McapResult<Option<(Arc<mcap::Channel<'static>>, u64)>> {
    loop {
        let Some(event) = f.reader.next_event() else {
            return Ok(None);
        };
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                // `Read` says retry on `Interrupted` (zero bytes would mean the end)
                let n = loop {
                    match f.file.read(f.reader.insert(need)) {
                        Ok(n) => break n,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return Err(e.into()),
                    }
                };
                f.reader.notify_read(n);
            }
            // the summary repeats schemas and channels: read on to the end magic (so a
            // truncated file is still reported) without taking its records
            LinearReadEvent::Record {
                opcode: op::DATA_END,
                ..
            } => f.past_data_end = true,
            LinearReadEvent::Record { opcode, data: body } => {
                // only schemas, channels and messages are read (the chunks' own records
                // are checked by the linear reader; message indexes, statistics and the
                // like are not needed, and parsing them would allocate per chunk)
                if f.past_data_end || !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
                    continue;
                }
                match mcap::parse_record(opcode, body)? {
                    Record::Schema { header, data } => {
                        f.channels.add_schema_from_slice(header, &data)?
                    }
                    Record::Channel(channel) => f.channels.add_channel(channel)?,
                    Record::Message {
                        header,
                        data: payload,
                    } => {
                        let channel = f.channels.get(header.channel_id).ok_or(
                            mcap::McapError::UnknownChannel(header.sequence, header.channel_id),
                        )?;
                        data.clear();
                        data.extend_from_slice(&payload);
                        return Ok(Some((channel, header.log_time)));
                    }
                    _ => {}
                }
            }
        }
    }
}

impl Iterator for BagMessages {
    type Item = Result<BagMessage, RosError>;

    /// The next message in a new buffer (see [`BagMessages::next_into`] to reuse one).
    fn next(&mut self) -> Option<Self::Item> {
        let mut m = BagMessage::default();
        self.next_into(&mut m).map(|r| r.map(|()| m))
    }
}
