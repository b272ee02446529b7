//! What can go wrong with a bag. Damage found while reading is a [`Problem`] (the read
//! goes on past it where the file allows); a [`BagError`] stops the operation.

use std::path::PathBuf;

/// An operation on a bag failed.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("{path}: metadata: {source}")]
    Metadata {
        path: PathBuf,
        #[source]
        source: serde_yaml_ng::Error,
    },
    #[error("bag directory {0} exists and is not empty (ros2 bag record refuses it too)")]
    Exists(PathBuf),
    #[error("{0} is neither a bag directory nor an .mcap file")]
    NotABag(PathBuf),
    #[error("topic {topic}: {reason}")]
    Topic { topic: String, reason: String },
    #[error("no schema for {type_name}: {reason}")]
    Schema { type_name: String, reason: String },
    #[error("unknown topic id {0} (not from this writer's add_topic)")]
    UnknownTopicId(usize),
}

/// Damage or an inconsistency found while reading, with where it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    #[error(
        "{file}: truncated at offset {offset}: record needs {needed} bytes, {available} left; \
         everything before it was read"
    )]
    Truncated {
        file: String,
        offset: u64,
        needed: u64,
        available: u64,
    },
    #[error("{file}: not an MCAP file (bad magic at offset 0)")]
    BadMagic { file: String },
    #[error("{file}: corrupt chunk at offset {offset} ({topics}): {reason}; skipped")]
    CorruptChunk {
        file: String,
        offset: u64,
        /// Topics the chunk's message indexes name, or "topics unknown".
        topics: String,
        reason: String,
    },
    #[error("{file}: bad record at offset {offset}: {reason}; skipped")]
    BadRecord {
        file: String,
        offset: u64,
        reason: String,
    },
    #[error("{file}: message at offset {offset} names unknown channel {channel_id}; skipped")]
    UnknownChannel {
        file: String,
        offset: u64,
        channel_id: u16,
    },
    #[error(
        "{file}: topic {topic}: schema {schema} has encoding {encoding:?}, not ros2msg; \
         its messages are read raw but not decoded"
    )]
    UnknownSchemaEncoding {
        file: String,
        topic: String,
        schema: String,
        encoding: String,
    },
    #[error("{file}: topic {topic}: message encoding {encoding:?}, not cdr")]
    UnknownMessageEncoding {
        file: String,
        topic: String,
        encoding: String,
    },
    #[error("{file}: no end magic: the writer did not finish (killed?); read up to the damage")]
    Unfinished { file: String },
    #[error(
        "{file}: the chunk at offset {offset} was still being written when the writer \
         stopped (its length is the placeholder of an open chunk): its messages are lost, \
         everything before it was read"
    )]
    OpenChunk { file: String, offset: u64 },
}
