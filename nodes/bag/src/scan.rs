//! Walking one MCAP file record by record, so damage is located and survived: a file
//! cut short (a killed recorder) yields everything before the cut, a chunk that fails
//! its CRC or decompression is skipped whole (none of its messages can be trusted)
//! and reading goes on at the next record. The summary section is not needed: we read
//! the data section, which also works for files that never got one.

use crate::{Problem, record_bounds};
use mcap::records::{MessageHeader, Record};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Opcode (1) and record length (8).
const RECORD_PREFIX_BYTES: usize = 9;
/// Largest uncompressed chunk believed (rosbag2 writes 768 KiB by default), bytes.
const MAX_CHUNK_BYTES: u64 = 1 << 30;
/// Op code of a Chunk record (MCAP spec).
const CHUNK_OP: u8 = 0x06;

/// A channel with its schema resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    /// Schema name (the ROS type, `pkg/msg/Type`), empty without a schema.
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema_text: String,
    pub metadata: BTreeMap<String, String>,
}

/// What the walk finds, in file order.
pub enum Event<'a> {
    Channel(&'a Arc<ChannelInfo>),
    Message {
        channel: &'a Arc<ChannelInfo>,
        header: &'a MessageHeader,
        data: &'a [u8],
        /// File offset of the message record, or of the chunk holding it.
        offset: u64,
        /// Position in its chunk (0 when not in one).
        index_in_chunk: usize,
    },
    Chunk {
        compression: &'a str,
    },
    Metadata(&'a mcap::records::Metadata),
    Problem(Problem),
}

struct Walk<'v> {
    file: String,
    schemas: BTreeMap<u16, (String, String, String)>,
    channels: BTreeMap<u16, Arc<ChannelInfo>>,
    visit: &'v mut dyn FnMut(Event) -> ControlFlow<()>,
}

/// Walks `data` (a whole MCAP file named `file`), calling `visit` for each event until
/// it breaks or the data ends.
pub fn walk(file: &str, data: &[u8], visit: &mut dyn FnMut(Event) -> ControlFlow<()>) {
    let mut walk = Walk {
        file: file.to_owned(),
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
        visit,
    };
    if data.len() < MAGIC.len() || &data[..MAGIC.len()] != MAGIC {
        let _ = (walk.visit)(Event::Problem(Problem::BadMagic {
            file: file.to_owned(),
        }));
        return;
    }
    let _ = walk.records(data);
}

impl Walk<'_> {
    fn problem(&mut self, p: Problem) -> ControlFlow<()> {
        (self.visit)(Event::Problem(p))
    }

    fn records(&mut self, data: &[u8]) -> ControlFlow<()> {
        let mut pos = MAGIC.len();
        loop {
            let rest = &data[pos..];
            if rest.len() < RECORD_PREFIX_BYTES {
                // A finished file ends in its footer; the loop leaves at the footer.
                if !rest.is_empty() {
                    self.problem(Problem::Truncated {
                        file: self.file.clone(),
                        offset: pos as u64,
                        needed: RECORD_PREFIX_BYTES as u64,
                        available: rest.len() as u64,
                    })?;
                }
                return self.problem(Problem::Unfinished {
                    file: self.file.clone(),
                });
            }
            let op = rest[0];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&rest[1..RECORD_PREFIX_BYTES]);
            let len = u64::from_le_bytes(len_bytes);
            let available = (rest.len() - RECORD_PREFIX_BYTES) as u64;
            if len > available {
                // Writers put u64::MAX where a chunk's length goes until it is closed.
                self.problem(match (op, len) {
                    (CHUNK_OP, u64::MAX) => Problem::OpenChunk {
                        file: self.file.clone(),
                        offset: pos as u64,
                    },
                    _ => Problem::Truncated {
                        file: self.file.clone(),
                        offset: pos as u64,
                        needed: len,
                        available,
                    },
                })?;
                return self.problem(Problem::Unfinished {
                    file: self.file.clone(),
                });
            }
            // len <= available <= usize::MAX.
            let body = &rest[RECORD_PREFIX_BYTES..RECORD_PREFIX_BYTES + len as usize];
            let offset = pos as u64;
            pos += RECORD_PREFIX_BYTES + len as usize;
            match record_bounds::parse(op, body) {
                Ok(Record::Footer(_)) | Ok(Record::DataEnd(_)) => return ControlFlow::Continue(()),
                Ok(Record::Chunk { header, data }) => {
                    (self.visit)(Event::Chunk {
                        compression: &header.compression,
                    })?;
                    self.chunk(offset, header, &data)?;
                }
                Ok(record) => self.record(record, offset, 0)?,
                Err(reason) => self.problem(Problem::BadRecord {
                    file: self.file.clone(),
                    offset,
                    reason,
                })?,
            }
        }
    }

    /// Decodes a whole chunk before handing out any of it: the CRC covers the chunk,
    /// so a message is only good once every byte of its chunk checked out.
    fn chunk(
        &mut self,
        offset: u64,
        header: mcap::records::ChunkHeader,
        data: &[u8],
    ) -> ControlFlow<()> {
        let corrupt = |file: &str, reason: String| Problem::CorruptChunk {
            file: file.to_owned(),
            offset,
            topics: "topics unknown".into(),
            reason,
        };
        let records = match decompress(&header, data) {
            Ok(r) => r,
            Err(reason) => return self.problem(corrupt(&self.file, reason)),
        };
        // The same bounds checks as the file's own records: mcap's ChunkReader would
        // allocate whatever length a damaged record inside claims.
        let mut pos = 0;
        let mut index = 0;
        while pos < records.len() {
            let rest = &records[pos..];
            let len = rest
                .get(1..RECORD_PREFIX_BYTES)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")));
            let Some(len) = len.filter(|&l| l <= (rest.len() - RECORD_PREFIX_BYTES) as u64) else {
                return self.problem(corrupt(
                    &self.file,
                    format!("record {index} at byte {pos} of the chunk runs past its end"),
                ));
            };
            let body = &rest[RECORD_PREFIX_BYTES..RECORD_PREFIX_BYTES + len as usize];
            match record_bounds::parse(rest[0], body) {
                Ok(record) => self.record(record, offset, index)?,
                Err(e) => {
                    return self.problem(corrupt(&self.file, format!("record {index}: {e}")));
                }
            }
            pos += RECORD_PREFIX_BYTES + len as usize;
            index += 1;
        }
        ControlFlow::Continue(())
    }

    fn record(&mut self, record: Record, offset: u64, index_in_chunk: usize) -> ControlFlow<()> {
        match record {
            Record::Schema { header, data } => {
                let text = String::from_utf8_lossy(&data).into_owned();
                self.schemas
                    .insert(header.id, (header.name, header.encoding, text));
            }
            Record::Channel(c) => {
                if self.channels.contains_key(&c.id) {
                    return ControlFlow::Continue(());
                }
                let (schema_name, schema_encoding, schema_text) =
                    self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                let info = Arc::new(ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    schema_name,
                    schema_encoding,
                    schema_text,
                    metadata: c.metadata,
                });
                if info.schema_encoding != "ros2msg" {
                    self.problem(Problem::UnknownSchemaEncoding {
                        file: self.file.clone(),
                        topic: info.topic.clone(),
                        schema: info.schema_name.clone(),
                        encoding: info.schema_encoding.clone(),
                    })?;
                }
                if info.message_encoding != "cdr" {
                    self.problem(Problem::UnknownMessageEncoding {
                        file: self.file.clone(),
                        topic: info.topic.clone(),
                        encoding: info.message_encoding.clone(),
                    })?;
                }
                self.channels.insert(info.id, info.clone());
                (self.visit)(Event::Channel(&info))?;
            }
            Record::Message { header, data } => match self.channels.get(&header.channel_id) {
                Some(channel) => {
                    let channel = channel.clone();
                    (self.visit)(Event::Message {
                        channel: &channel,
                        header: &header,
                        data: &data,
                        offset,
                        index_in_chunk,
                    })?;
                }
                None => self.problem(Problem::UnknownChannel {
                    file: self.file.clone(),
                    offset,
                    channel_id: header.channel_id,
                })?,
            },
            Record::Metadata(m) => (self.visit)(Event::Metadata(&m))?,
            _ => {}
        }
        ControlFlow::Continue(())
    }
}

/// A chunk's records, decompressed, checked against the sizes and CRC its header
/// gives; the reason when they do not match.
fn decompress<'a>(
    header: &mcap::records::ChunkHeader,
    data: &'a [u8],
) -> Result<std::borrow::Cow<'a, [u8]>, String> {
    use std::borrow::Cow;
    use std::io::Read;
    let claimed = header.uncompressed_size;
    if claimed > MAX_CHUNK_BYTES {
        return Err(format!("claims {claimed} bytes uncompressed"));
    }
    // Decoded as a stream into a buffer that grows with what the data really holds:
    // allocating the claimed size up front lets a few damaged bytes ask for a GiB.
    let decoded = |decoder: std::io::Result<Box<dyn Read + 'a>>, name: &str| {
        let mut out = Vec::with_capacity(claimed.min(data.len() as u64 * 4 + 64) as usize);
        decoder
            .and_then(|d| d.take(claimed + 1).read_to_end(&mut out))
            .map_err(|e| format!("{name}: {e}"))?;
        Ok::<_, String>(Cow::Owned(out))
    };
    let records: Cow<[u8]> = match header.compression.as_str() {
        "" => Cow::Borrowed(data),
        "zstd" => decoded(
            zstd::stream::read::Decoder::new(data).map(|d| Box::new(d) as Box<dyn Read>),
            "zstd",
        )?,
        "lz4" => decoded(
            lz4::Decoder::new(data).map(|d| Box::new(d) as Box<dyn Read>),
            "lz4",
        )?,
        other => return Err(format!("unknown compression {other:?}")),
    };
    if records.len() as u64 != claimed {
        return Err(format!(
            "{} bytes of records where the header says {claimed}",
            records.len()
        ));
    }
    let crc = crc32fast::hash(&records);
    if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
        return Err(format!(
            "CRC {crc:08x} of the records, the header says {:08x}",
            header.uncompressed_crc
        ));
    }
    Ok(records)
}
