//! Reading a bag: a rosbag2 directory (metadata.yaml and its files, ours or another
//! writer's), a directory of .mcap files without metadata (a killed recorder), or one
//! .mcap file. Messages come in file order, which rosbag2 writes in receive order.
//! Damage is reported as [`Problem`]s alongside everything that could be read.

use crate::metadata::{self, BagMetadata};
use crate::qos::{self, QosProfile};
use crate::scan::{self, ChannelInfo, Event};
use crate::{BagError, Problem};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One message as read, borrowed from the file buffer.
pub struct BagMessage<'a> {
    pub channel: &'a ChannelInfo,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub sequence: u32,
    /// The CDR payload, encapsulation header included.
    pub data: &'a [u8],
    /// File name within the bag.
    pub file: &'a str,
    /// File offset of the message record, or of the chunk holding it.
    pub offset: u64,
    pub index_in_chunk: usize,
}

impl BagMessage<'_> {
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }

    /// ROS type name (`pkg/msg/Type`) from the schema.
    pub fn type_name(&self) -> &str {
        &self.channel.schema_name
    }

    /// Where the message is, for error messages: `file@offset[#index]`.
    pub fn location(&self) -> String {
        match self.index_in_chunk {
            0 => format!("{}@{}", self.file, self.offset),
            i => format!("{}@{} (message {i} of the chunk)", self.file, self.offset),
        }
    }
}

/// What a read found about one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSummary {
    pub name: String,
    pub type_name: String,
    pub message_encoding: String,
    pub schema_encoding: String,
    pub count: u64,
    pub offered_qos: Vec<QosProfile>,
    pub type_hash: String,
}

/// The outcome of a read.
#[derive(Debug, Clone, Default)]
pub struct ReadReport {
    pub messages: u64,
    pub payload_bytes: u64,
    /// Topics in order of first appearance.
    pub topics: Vec<TopicSummary>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    /// Chunk count per compression (`""` is none).
    pub chunk_compression: BTreeMap<String, u64>,
    /// `rosbag2` metadata records found.
    pub rosbag2_records: usize,
    pub problems: Vec<Problem>,
    /// True when `visit` stopped the read.
    pub stopped: bool,
}

impl ReadReport {
    pub fn duration_ns(&self) -> u64 {
        match (self.start_ns, self.end_ns) {
            (Some(s), Some(e)) => e.saturating_sub(s),
            _ => 0,
        }
    }
}

/// An opened bag; nothing is read until [`BagReader::read`].
#[derive(Debug, Clone)]
pub struct BagReader {
    path: PathBuf,
    files: Vec<PathBuf>,
    metadata: Option<BagMetadata>,
}

impl BagReader {
    /// Opens a bag directory (with or without metadata.yaml) or a single .mcap file.
    pub fn open(path: &Path) -> Result<BagReader, BagError> {
        if path.is_file() {
            return Ok(BagReader {
                path: path.to_owned(),
                files: vec![path.to_owned()],
                metadata: None,
            });
        }
        if !path.is_dir() {
            return Err(BagError::NotABag(path.to_owned()));
        }
        let metadata = match path.join(metadata::FILE_NAME).exists() {
            true => Some(BagMetadata::read_dir(path)?),
            false => None,
        };
        let listed: Vec<PathBuf> = metadata
            .iter()
            .flat_map(|m| m.relative_file_paths.iter().map(|f| path.join(f)))
            .filter(|p| p.is_file())
            .collect();
        let files = match listed.is_empty() {
            false => listed,
            // No metadata (a killed recorder) or none of its files: every .mcap here.
            true => mcap_files(path)?,
        };
        if files.is_empty() {
            return Err(BagError::NotABag(path.to_owned()));
        }
        Ok(BagReader {
            path: path.to_owned(),
            files,
            metadata,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// metadata.yaml, where the bag has one.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// Reads every file, calling `visit` for each message until it breaks. Fails only
    /// when a file cannot be read at all; damage inside files is in the report.
    pub fn read(
        &self,
        mut visit: impl FnMut(&BagMessage) -> ControlFlow<()>,
    ) -> Result<ReadReport, BagError> {
        let mut report = ReadReport::default();
        let mut topic_index: BTreeMap<String, usize> = BTreeMap::new();
        for path in &self.files {
            let data = std::fs::read(path).map_err(|source| BagError::Io {
                path: path.clone(),
                source,
            })?;
            let file = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut on_event = |event: Event| -> ControlFlow<()> {
                match event {
                    Event::Channel(channel) => {
                        note_topic(&mut report, &mut topic_index, channel);
                    }
                    Event::Message {
                        channel,
                        header,
                        data,
                        offset,
                        index_in_chunk,
                    } => {
                        let message = BagMessage {
                            channel,
                            log_time_ns: header.log_time,
                            publish_time_ns: header.publish_time,
                            sequence: header.sequence,
                            data,
                            file: &file,
                            offset,
                            index_in_chunk,
                        };
                        report.messages += 1;
                        report.payload_bytes += data.len() as u64;
                        let t = header.log_time;
                        report.start_ns = Some(report.start_ns.map_or(t, |s| s.min(t)));
                        report.end_ns = Some(report.end_ns.map_or(t, |e| e.max(t)));
                        if let Some(&i) = topic_index.get(&channel.topic) {
                            report.topics[i].count += 1;
                        }
                        if visit(&message).is_break() {
                            report.stopped = true;
                            return ControlFlow::Break(());
                        }
                    }
                    Event::Chunk { compression, .. } => {
                        *report
                            .chunk_compression
                            .entry(compression.to_owned())
                            .or_default() += 1;
                    }
                    Event::Metadata(m) => {
                        if m.name == "rosbag2" {
                            report.rosbag2_records += 1;
                        }
                    }
                    Event::Problem(p) => report.problems.push(p),
                }
                ControlFlow::Continue(())
            };
            scan::walk(&file, &data, &mut on_event);
            if report.stopped {
                break;
            }
        }
        Ok(report)
    }

    /// Reads everything and only reports (counts, topics, problems).
    pub fn summarize(&self) -> Result<ReadReport, BagError> {
        self.read(|_| ControlFlow::Continue(()))
    }
}

fn note_topic(
    report: &mut ReadReport,
    index: &mut BTreeMap<String, usize>,
    channel: &Arc<ChannelInfo>,
) {
    if index.contains_key(&channel.topic) {
        return;
    }
    let offered_qos = channel
        .metadata
        .get("offered_qos_profiles")
        .and_then(|q| qos::from_yaml_string(q).ok())
        .unwrap_or_default();
    report.topics.push(TopicSummary {
        name: channel.topic.clone(),
        type_name: channel.schema_name.clone(),
        message_encoding: channel.message_encoding.clone(),
        schema_encoding: channel.schema_encoding.clone(),
        count: 0,
        offered_qos,
        type_hash: channel
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
    });
    index.insert(channel.topic.clone(), report.topics.len() - 1);
}

/// The .mcap files of a directory, in name order with numeric suffixes compared as
/// numbers (`bag_2` before `bag_10`).
fn mcap_files(dir: &Path) -> Result<Vec<PathBuf>, BagError> {
    let entries = std::fs::read_dir(dir).map_err(|source| BagError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort_by_key(|p| {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let number = stem
            .rsplit_once('_')
            .and_then(|(_, n)| n.parse::<u64>().ok());
        (number.is_none(), number, stem)
    });
    Ok(files)
}
