//! Writing a bag directory the way rosbag2_storage_mcap does in Jazzy: one or more
//! `<dir>_<n>.mcap` files (profile `ros2`, `ros2msg` schemas with the full dependency
//! text, `cdr` channels with `offered_qos_profiles` and `topic_type_hash`), chunked,
//! optionally zstd or lz4 compressed per chunk, split by size or duration, each file
//! closed with a `rosbag2` metadata record, and `metadata.yaml` beside them.

use crate::metadata::{
    BagMetadata, FileInformation, Nanoseconds, NanosecondsSinceEpoch, TopicInformation,
    TopicMetadata, VERSION,
};
use crate::qos::QosProfile;
use crate::{BagError, qos, type_hash, types};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Chunk compression. rosbag2 defaults to none; zstd is smaller, lz4 faster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    #[default]
    None,
    Zstd,
    Lz4,
}

impl Compression {
    /// Parses `none`, `zstd` or `lz4` (any case, as rosbag2's storage config spells
    /// them `Zstd`, `Lz4`).
    pub fn parse(name: &str) -> Option<Compression> {
        match name.to_ascii_lowercase().as_str() {
            "none" | "" => Some(Compression::None),
            "zstd" => Some(Compression::Zstd),
            "lz4" => Some(Compression::Lz4),
            _ => None,
        }
    }

    fn mcap(self) -> Option<mcap::Compression> {
        match self {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        }
    }
}

/// How to write: rosbag2's defaults unless set.
#[derive(Debug, Clone)]
pub struct WriterOptions {
    pub compression: Compression,
    /// Uncompressed bytes per chunk before it is closed (mcap-cpp's default, 768 KiB,
    /// which rosbag2 keeps). Smaller chunks lose less when the recorder is killed.
    pub chunk_size_bytes: u64,
    /// Start a new file once the current one holds about this many bytes.
    pub split_size_bytes: Option<u64>,
    /// Start a new file once the current one spans this much log time.
    pub split_duration_ns: Option<u64>,
    /// metadata.yaml's `custom_data` (as `ros2 bag record --custom-data KEY=VALUE`):
    /// the graph scripts note the simulator's seed here.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: Compression::None,
            chunk_size_bytes: 768 * 1024,
            split_size_bytes: None,
            split_duration_ns: None,
            custom_data: BTreeMap::new(),
        }
    }
}

/// A topic to record: name, type and what its publishers offered.
#[derive(Debug, Clone)]
pub struct TopicSpec {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    pub offered_qos: Vec<QosProfile>,
    /// The full `ros2msg` text; `None` takes auv_msgs' text for a known type.
    pub schema_text: Option<String>,
}

impl TopicSpec {
    /// A topic of a type auv_msgs knows, offered with the default publisher QoS.
    pub fn known(name: &str, type_name: &str) -> TopicSpec {
        TopicSpec {
            name: name.to_owned(),
            type_name: types::normalize(type_name),
            offered_qos: vec![QosProfile::publisher_default()],
            schema_text: None,
        }
    }
}

/// Handle of a topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

struct Topic {
    spec: TopicSpec,
    schema: String,
    type_hash: String,
    count: u64,
    sequence: u32,
}

struct OpenFile {
    name: String,
    writer: mcap::Writer<BufWriter<File>>,
    /// Topic index -> channel id in this file.
    channels: Vec<u16>,
    /// Schema name -> id in this file.
    schemas: BTreeMap<String, u16>,
    approx_bytes: u64,
    stats: Span,
}

/// Message count and log-time range.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    count: u64,
    start_ns: Option<u64>,
    end_ns: u64,
}

impl Span {
    fn add(&mut self, t_ns: u64) {
        self.count += 1;
        self.start_ns = Some(self.start_ns.map_or(t_ns, |s| s.min(t_ns)));
        self.end_ns = self.end_ns.max(t_ns);
    }
    fn start(&self) -> u64 {
        self.start_ns.unwrap_or(0)
    }
    fn duration(&self) -> u64 {
        self.start_ns.map_or(0, |s| self.end_ns.saturating_sub(s))
    }
}

/// Rough per-message overhead of a message record and its index entry [bytes], for
/// size-based splitting before the chunk reaches the file.
const MESSAGE_OVERHEAD_BYTES: u64 = 47;

/// Records messages into a rosbag2 bag directory. Call [`BagWriter::finish`]: without
/// it the last chunk and the summary are lost (readers still recover earlier chunks).
pub struct BagWriter {
    dir: PathBuf,
    base: String,
    options: WriterOptions,
    topics: Vec<Topic>,
    file: Option<OpenFile>,
    done_files: Vec<FileInformation>,
    next_index: usize,
    total: Span,
    bytes_written: u64,
}

impl BagWriter {
    /// Creates the bag directory `dir` (it must not exist, or be empty) and its first
    /// file.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<BagWriter, BagError> {
        let io = |source| BagError::Io {
            path: dir.to_owned(),
            source,
        };
        if dir.exists() {
            if std::fs::read_dir(dir).map_err(io)?.next().is_some() {
                return Err(BagError::Exists(dir.to_owned()));
            }
        } else {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let base = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "bag".to_owned());
        let mut writer = BagWriter {
            dir: dir.to_owned(),
            base,
            options,
            topics: Vec::new(),
            file: None,
            done_files: Vec::new(),
            next_index: 0,
            total: Span::default(),
            bytes_written: 0,
        };
        writer.open_next_file()?;
        Ok(writer)
    }

    /// Adds a topic (its schema and channel go into the current and every later file).
    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<TopicId, BagError> {
        if self.topics.iter().any(|t| t.spec.name == spec.name) {
            return Err(BagError::Topic {
                topic: spec.name,
                reason: "added twice".into(),
            });
        }
        let schema = match &spec.schema_text {
            Some(text) => text.clone(),
            None => types::schema_text(&spec.type_name).map_err(|e| BagError::Schema {
                type_name: spec.type_name.clone(),
                reason: e.to_string(),
            })?,
        };
        let type_hash = type_hash::type_hash(&spec.type_name)
            .unwrap_or_default()
            .to_owned();
        self.topics.push(Topic {
            spec,
            schema,
            type_hash,
            count: 0,
            sequence: 0,
        });
        let index = self.topics.len() - 1;
        if let Some(file) = self.file.as_mut() {
            let path = self.dir.join(&file.name);
            register(file, &self.topics[index], &path)?;
        }
        Ok(TopicId(index))
    }

    /// Writes one serialized (CDR) message. `log_time_ns` is when it was received (the
    /// order of record), `publish_time_ns` when it was sent or stamped.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        if topic.0 >= self.topics.len() {
            return Err(BagError::UnknownTopicId(topic.0));
        }
        if self.should_split(log_time_ns) {
            self.close_file()?;
            self.open_next_file()?;
        }
        let file = self.file.as_mut().ok_or_else(|| BagError::Topic {
            topic: self.topics[topic.0].spec.name.clone(),
            reason: "writer already finished".into(),
        })?;
        let t = &mut self.topics[topic.0];
        let header = mcap::records::MessageHeader {
            channel_id: file.channels[topic.0],
            sequence: t.sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        let path = &self.dir;
        file.writer
            .write_to_known_channel(&header, data)
            .map_err(|source| BagError::Mcap {
                path: path.join(&file.name),
                source,
            })?;
        t.sequence = t.sequence.wrapping_add(1);
        t.count += 1;
        file.approx_bytes += data.len() as u64 + MESSAGE_OVERHEAD_BYTES;
        file.stats.add(log_time_ns);
        self.total.add(log_time_ns);
        self.bytes_written += data.len() as u64;
        Ok(())
    }

    /// Closes the open chunk and writes it through to the file, so a recorder killed
    /// after this loses nothing written before it (a chunk is only readable once
    /// closed). Chunks get smaller, and compress less, the more often this is called.
    pub fn flush(&mut self) -> Result<(), BagError> {
        let Some(file) = self.file.as_mut() else {
            return Ok(());
        };
        file.writer.flush().map_err(|source| BagError::Mcap {
            path: self.dir.join(&file.name),
            source,
        })
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.total.count
    }

    /// Payload bytes written so far.
    pub fn payload_bytes(&self) -> u64 {
        self.bytes_written
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Closes the last file (summary, `rosbag2` record) and writes metadata.yaml.
    pub fn finish(mut self) -> Result<BagMetadata, BagError> {
        self.close_file()?;
        let metadata = self.metadata();
        metadata.write_dir(&self.dir)?;
        Ok(metadata)
    }

    fn should_split(&self, log_time_ns: u64) -> bool {
        let Some(file) = &self.file else {
            return false;
        };
        if file.stats.count == 0 {
            return false;
        }
        let by_size = self
            .options
            .split_size_bytes
            .is_some_and(|max| file.approx_bytes >= max);
        let by_time = self
            .options
            .split_duration_ns
            .is_some_and(|max| log_time_ns.saturating_sub(file.stats.start()) >= max);
        by_size || by_time
    }

    fn open_next_file(&mut self) -> Result<(), BagError> {
        let name = format!("{}_{}.mcap", self.base, self.next_index);
        self.next_index += 1;
        let path = self.dir.join(&name);
        let handle = File::create(&path).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("auv_bag {}", env!("CARGO_PKG_VERSION")))
            .compression(self.options.compression.mcap())
            .chunk_size(Some(self.options.chunk_size_bytes))
            .create(BufWriter::with_capacity(1 << 20, handle))
            .map_err(|source| BagError::Mcap {
                path: path.clone(),
                source,
            })?;
        let mut file = OpenFile {
            name,
            writer,
            channels: Vec::new(),
            schemas: BTreeMap::new(),
            approx_bytes: 0,
            stats: Span::default(),
        };
        for topic in &self.topics {
            register(&mut file, topic, &path)?;
        }
        self.file = Some(file);
        Ok(())
    }

    fn close_file(&mut self) -> Result<(), BagError> {
        let Some(mut file) = self.file.take() else {
            return Ok(());
        };
        self.done_files.push(FileInformation {
            path: file.name.clone(),
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: file.stats.start(),
            },
            duration: Nanoseconds {
                nanoseconds: file.stats.duration(),
            },
            message_count: file.stats.count,
        });
        let path = self.dir.join(&file.name);
        let mcap_error = |source| BagError::Mcap {
            path: path.clone(),
            source,
        };
        let record = self
            .metadata()
            .to_record_yaml()
            .map_err(|source| BagError::Metadata {
                path: path.clone(),
                source,
            })?;
        file.writer
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".into(),
                metadata: BTreeMap::from([("serialized_metadata".to_owned(), record)]),
            })
            .map_err(mcap_error)?;
        file.writer.finish().map_err(mcap_error)?;
        let mut inner = file.writer.into_inner();
        std::io::Write::flush(&mut inner).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        Ok(())
    }

    /// The bag's metadata as of now (files closed so far, every topic's count).
    fn metadata(&self) -> BagMetadata {
        BagMetadata {
            version: VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds {
                nanoseconds: self.total.duration(),
            },
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: self.total.start(),
            },
            message_count: self.total.count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicInformation {
                    topic_metadata: TopicMetadata {
                        name: t.spec.name.clone(),
                        type_name: t.spec.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: t.spec.offered_qos.clone(),
                        type_description_hash: t.type_hash.clone(),
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: self.done_files.iter().map(|f| f.path.clone()).collect(),
            files: self.done_files.clone(),
            custom_data: (!self.options.custom_data.is_empty())
                .then(|| self.options.custom_data.clone()),
            ros_distro: "jazzy".into(),
        }
    }
}

/// Adds a topic's schema (once per type) and channel to an open file.
fn register(file: &mut OpenFile, topic: &Topic, path: &Path) -> Result<(), BagError> {
    let mcap_error = |source| BagError::Mcap {
        path: path.to_owned(),
        source,
    };
    let type_name = &topic.spec.type_name;
    let schema_id = match file.schemas.get(type_name) {
        Some(id) => *id,
        None => {
            let id = file
                .writer
                .add_schema(type_name, "ros2msg", topic.schema.as_bytes())
                .map_err(mcap_error)?;
            file.schemas.insert(type_name.clone(), id);
            id
        }
    };
    let metadata = BTreeMap::from([
        (
            "offered_qos_profiles".to_owned(),
            qos::to_yaml_string(&topic.spec.offered_qos),
        ),
        ("topic_type_hash".to_owned(), topic.type_hash.clone()),
    ]);
    let channel = file
        .writer
        .add_channel(schema_id, &topic.spec.name, "cdr", &metadata)
        .map_err(mcap_error)?;
    file.channels.push(channel);
    Ok(())
}
