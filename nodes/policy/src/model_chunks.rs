//! A model file as a sequence of [`ModelChunk`] messages (a distributed learner's
//! `/train/model`, read by rollout workers and by policy_node's `model_topic`), each small enough to travel as
//! one UDP datagram (RustDDS fragments anything larger, and a lost fragment costs the
//! whole sample's repair), and the reader's side that puts a version back together and
//! checks its size and SHA-256 before anyone runs it.

use auv_msgs::auv::ModelChunk;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// Bytes of model data per chunk: with the message's header fields it stays under a
/// 64 KiB datagram.
pub const CHUNK_BYTES: usize = 60_000;

/// Lowercase hex SHA-256 of `bytes`, as sha256sum prints it.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `bytes` of model `version` as chunks of at most `chunk_bytes`.
pub fn split(
    version: u64,
    bytes: &[u8],
    run_finished: bool,
    chunk_bytes: usize,
) -> Vec<ModelChunk> {
    let sha256 = sha256_hex(bytes);
    let pieces: Vec<&[u8]> = match bytes.is_empty() {
        true => vec![&[]],
        false => bytes.chunks(chunk_bytes.max(1)).collect(),
    };
    let count = pieces.len() as u32;
    pieces
        .into_iter()
        .enumerate()
        .map(|(index, data)| ModelChunk {
            version,
            run_finished,
            sha256: sha256.clone(),
            size: bytes.len() as u64,
            index: index as u32,
            count,
            data: data.to_vec(),
        })
        .collect()
}

/// A model put back together from its chunks, size and hash checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    pub version: u64,
    pub run_finished: bool,
    pub sha256: String,
    pub bytes: Vec<u8>,
}

/// A chunk or a reassembled model that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChunkError {
    #[error("model version {version}: chunk {index} of {count} is out of range")]
    Index {
        version: u64,
        index: u32,
        count: u32,
    },
    #[error(
        "model version {version}: chunk {index} disagrees with the version's other chunks \
         on the count, size or hash"
    )]
    Inconsistent { version: u64, index: u32 },
    #[error("model version {version}: the chunks hold {got} bytes where the model has {size}")]
    Size { version: u64, got: u64, size: u64 },
    #[error("model version {version}: SHA-256 {got} where the learner announced {sha256}")]
    Hash {
        version: u64,
        got: String,
        sha256: String,
    },
}

/// The chunks of versions not yet complete; versions older than the newest one handed
/// out are ignored, and so is that one again, unless it comes back as the run's last
/// model (the learner announces its final network once more, finished).
#[derive(Debug, Default)]
pub struct Reassembly {
    partial: BTreeMap<(u64, bool), BTreeMap<u32, ModelChunk>>,
    done: Option<(u64, bool)>,
}

impl Reassembly {
    /// Takes one chunk; returns the model once this chunk completes a version newer
    /// than the last one returned.
    pub fn push(&mut self, chunk: ModelChunk) -> Result<Option<Assembled>, ChunkError> {
        let version = chunk.version;
        let key = (version, chunk.run_finished);
        if self.done.is_some_and(|d| key <= d) {
            return Ok(None);
        }
        if chunk.count == 0 || chunk.index >= chunk.count {
            return Err(ChunkError::Index {
                version,
                index: chunk.index,
                count: chunk.count,
            });
        }
        let parts = self.partial.entry(key).or_default();
        if let Some(first) = parts.values().next() {
            let same = first.count == chunk.count
                && first.size == chunk.size
                && first.sha256 == chunk.sha256;
            if !same {
                let index = chunk.index;
                self.partial.remove(&key);
                return Err(ChunkError::Inconsistent { version, index });
            }
        }
        let count = chunk.count as usize;
        parts.insert(chunk.index, chunk);
        if parts.len() < count {
            return Ok(None);
        }
        let parts = self.partial.remove(&key).unwrap_or_default();
        self.partial.retain(|&k, _| k > key);
        self.done = Some(key);
        let first = parts.values().next().cloned().unwrap_or_default();
        let bytes: Vec<u8> = parts.into_values().flat_map(|c| c.data).collect();
        if bytes.len() as u64 != first.size {
            return Err(ChunkError::Size {
                version,
                got: bytes.len() as u64,
                size: first.size,
            });
        }
        let got = sha256_hex(&bytes);
        if got != first.sha256 {
            return Err(ChunkError::Hash {
                version,
                got,
                sha256: first.sha256,
            });
        }
        Ok(Some(Assembled {
            version,
            run_finished: first.run_finished,
            sha256: got,
            bytes,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(n: usize) -> Vec<u8> {
        (0..n).map(|i| (i * 31 % 251) as u8).collect()
    }

    #[test]
    fn chunks_in_any_order_give_the_model_back() {
        let bytes = model(250_001);
        let mut chunks = split(3, &bytes, false, CHUNK_BYTES);
        assert_eq!(chunks.len(), 5);
        assert!(chunks.iter().all(|c| c.data.len() <= CHUNK_BYTES));
        chunks.reverse();
        let mut r = Reassembly::default();
        let last = chunks.pop().unwrap();
        for c in chunks {
            assert_eq!(r.push(c).unwrap(), None);
        }
        let m = r.push(last).unwrap().expect("complete");
        assert_eq!((m.version, m.bytes.len()), (3, bytes.len()));
        assert_eq!(m.bytes, bytes);
        assert_eq!(m.sha256, sha256_hex(&bytes));
        // The same version again (a transient-local replay) is not news.
        assert_eq!(
            r.push(split(3, &bytes, false, CHUNK_BYTES)[0].clone())
                .unwrap(),
            None
        );
    }

    #[test]
    fn a_damaged_chunk_fails_the_hash_and_an_older_version_is_ignored() {
        let bytes = model(1000);
        let mut c = split(2, &bytes, false, 400);
        c[1].data[0] ^= 1;
        let mut r = Reassembly::default();
        let mut result = Ok(None);
        for chunk in c {
            result = r.push(chunk);
        }
        assert!(
            matches!(result, Err(ChunkError::Hash { version: 2, .. })),
            "{result:?}"
        );
        for chunk in split(5, &bytes, false, 400) {
            result = r.push(chunk);
        }
        assert!(!result.unwrap().expect("version 5").run_finished);
        // The run's end: the same network again, finished.
        let last = r.push(split(5, &bytes, true, 4000)[0].clone()).unwrap();
        assert!(last.expect("the finished copy").run_finished);
        assert_eq!(
            r.push(split(4, &bytes, false, 4000)[0].clone()).unwrap(),
            None
        );
    }

    #[test]
    fn chunks_that_disagree_are_refused_by_name() {
        let mut r = Reassembly::default();
        let a = split(1, &model(900), false, 400);
        let b = split(1, &model(901), false, 400);
        r.push(a[0].clone()).unwrap();
        let e = r.push(b[1].clone()).unwrap_err();
        assert_eq!(
            e,
            ChunkError::Inconsistent {
                version: 1,
                index: 1
            }
        );
        let mut bad = a[0].clone();
        bad.index = 7;
        assert!(
            r.push(bad)
                .unwrap_err()
                .to_string()
                .contains("chunk 7 of 3")
        );
    }
}
