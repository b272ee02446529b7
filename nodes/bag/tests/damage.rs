//! Bad input never panics and never hides what is readable: a file cut anywhere
//! gives back every message of its complete chunks; a corrupt chunk is skipped and
//! named by offset while later chunks still read; an unknown schema encoding and a
//! payload that does not match its schema are reported with topic and location.

mod common;

use auv_bag::sample;
use auv_bag::{BagReader, Problem, WriterOptions, check_bag};
use common::*;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

fn small_chunks() -> WriterOptions {
    WriterOptions {
        chunk_size_bytes: 1024,
        ..Default::default()
    }
}

/// Offsets of the chunk records of an MCAP file, from its top-level record framing,
/// and of its DataEnd record (the end of the data section).
fn chunk_offsets(data: &[u8]) -> (Vec<usize>, usize) {
    let mut pos = 8;
    let mut out = Vec::new();
    while pos + 9 <= data.len() {
        let len = u64::from_le_bytes(data[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if data[pos] == 0x06 {
            out.push(pos);
        }
        if data[pos] == 0x0F {
            break;
        }
        pos += 9 + len;
    }
    (out, pos)
}

fn messages(path: &Path) -> (Vec<Vec<u8>>, Vec<Problem>) {
    let mut got = Vec::new();
    let report = BagReader::open(path)
        .unwrap()
        .read(|m| {
            got.push(m.data.to_vec());
            ControlFlow::Continue(())
        })
        .unwrap();
    (got, report.problems)
}

#[test]
fn a_file_cut_anywhere_reads_up_to_its_last_complete_chunk() {
    let bag = scratch("truncated").join("bag");
    sample::write_sample_bag(&bag, small_chunks(), 30).unwrap();
    let file = only_file(&bag);
    let data = std::fs::read(&file).unwrap();
    let (chunks, data_end) = chunk_offsets(&data);
    assert!(chunks.len() > 10);
    let all: Vec<Vec<u8>> = sample_messages(30).into_iter().map(|(_, d)| d).collect();
    let cut_file = scratch("truncated_cut").join("cut.mcap");
    for cut in (0..data.len()).step_by(97).chain([8, 9, data.len() - 1]) {
        std::fs::write(&cut_file, &data[..cut]).unwrap();
        let (got, problems) = messages(&cut_file);
        // Whatever was read is a prefix of what was written.
        assert_eq!(got[..], all[..got.len()], "cut at {cut}");
        let complete = chunks
            .iter()
            .filter(|&&c| c < cut)
            .count()
            .saturating_sub(1);
        let expect_at_least = if complete == 0 {
            0
        } else {
            // Messages of chunks that end before the cut.
            let mut n = 0;
            BagReader::open(&file)
                .unwrap()
                .read(|m| {
                    if (m.offset as usize) < chunks[complete] {
                        n += 1;
                    }
                    ControlFlow::Continue(())
                })
                .unwrap();
            n
        };
        assert!(
            got.len() >= expect_at_least,
            "cut at {cut}: {} < {expect_at_least}",
            got.len()
        );
        // Past the data section only the summary (an index) is lost.
        if cut <= data_end {
            assert!(
                problems.iter().any(|p| matches!(
                    p,
                    Problem::Truncated { .. }
                        | Problem::Unfinished { .. }
                        | Problem::BadMagic { .. }
                )),
                "cut at {cut}: {problems:?}"
            );
        }
    }
}

#[test]
fn a_corrupt_chunk_is_skipped_and_named() {
    let bag = scratch("corrupt").join("bag");
    sample::write_sample_bag(&bag, small_chunks(), 30).unwrap();
    let file = only_file(&bag);
    let mut data = std::fs::read(&file).unwrap();
    let (chunks, _) = chunk_offsets(&data);
    let victim = chunks[3];
    // Inside the chunk's records, past its header (9 + 8 + 8 + 8 + 4 + 4 + 8 bytes).
    data[victim + 80] ^= 0xFF;
    std::fs::write(&file, &data).unwrap();
    let (got, problems) = messages(&file);
    let corrupt: Vec<&Problem> = problems
        .iter()
        .filter(|p| matches!(p, Problem::CorruptChunk { .. }))
        .collect();
    assert_eq!(corrupt.len(), 1, "{problems:?}");
    let text = corrupt[0].to_string();
    assert!(text.contains(&format!("offset {victim}")), "{text}");
    let all = sample_messages(30).len();
    assert!(
        got.len() < all && got.len() > all / 2,
        "{} of {all}",
        got.len()
    );
    let check = check_bag(&BagReader::open(&bag).unwrap()).unwrap();
    assert!(!check.is_clean());
    assert!(check.bad.is_empty(), "good chunks decode: {:?}", check.bad);
}

#[test]
fn a_record_inside_a_chunk_claiming_a_huge_length_is_reported_not_allocated() {
    // mcap's ChunkReader reserves whatever a record's length field says: a damaged
    // one aborted the process on a failed allocation of exabytes.
    let bag = scratch("huge_record").join("bag");
    sample::write_sample_bag(&bag, small_chunks(), 30).unwrap();
    let file = only_file(&bag);
    let mut data = std::fs::read(&file).unwrap();
    let (chunks, _) = chunk_offsets(&data);
    let victim = chunks[2];
    // Uncompressed chunk: header 9 + 8 + 8 + 8, CRC (4, zeroed: not checked), the
    // empty compression string (4), the records' length (8); then the first record's
    // opcode and its length.
    data[victim + 33..victim + 37].fill(0);
    let first = victim + 49;
    data[first + 1..first + 9].copy_from_slice(&(u64::MAX / 3).to_le_bytes());
    std::fs::write(&file, &data).unwrap();
    let (got, problems) = messages(&file);
    let corrupt: Vec<String> = problems
        .iter()
        .filter(|p| matches!(p, Problem::CorruptChunk { .. }))
        .map(|p| p.to_string())
        .collect();
    assert_eq!(corrupt.len(), 1, "{problems:?}");
    assert!(corrupt[0].contains("runs past its end"), "{}", corrupt[0]);
    assert!(got.len() > sample_messages(30).len() / 2);
}

#[test]
fn a_string_inside_a_record_claiming_gigabytes_is_reported_not_allocated() {
    // Found by the `mcap` fuzz target: a 78-byte file whose Header record's profile
    // string claims 2.4 GB, which mcap reserved before reading (out of memory under
    // the fuzzer's 2 GB limit); the record before it has a damaged library string.
    let data = [
        "894d434150300d0a0119000000000000000400000093000000007374645f6d7367732f6d7367",
        "d5ac740a011900000000000000040069939a9a8dbffbad8e6e300d0a011900000000000020686974",
    ]
    .concat();
    let bytes: Vec<u8> = (0..data.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&data[i..i + 2], 16).unwrap())
        .collect();
    let file = scratch("huge_string").join("x.mcap");
    std::fs::write(&file, bytes).unwrap();
    let (got, problems) = messages(&file);
    assert!(got.is_empty());
    let bad: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
    assert!(
        bad.iter()
            .any(|p| p.contains("profile claims 2473132036 bytes")),
        "{bad:?}"
    );
}

/// Writes a raw MCAP file: one channel per (topic, schema name, schema encoding),
/// each with the given payloads.
/// (topic, schema name, schema encoding, schema text, payloads).
type RawChannel<'a> = (&'a str, &'a str, &'a str, &'a str, Vec<Vec<u8>>);

fn raw_mcap(path: &Path, channels: &[RawChannel]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(file)
        .unwrap();
    for (topic, schema, encoding, text, payloads) in channels {
        let sid = w.add_schema(schema, encoding, text.as_bytes()).unwrap();
        let cid = w.add_channel(sid, topic, "cdr", &BTreeMap::new()).unwrap();
        for (k, p) in payloads.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: cid,
                sequence: k as u32,
                log_time: k as u64,
                publish_time: k as u64,
            };
            w.write_to_known_channel(&header, p).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn unknown_schema_encoding_and_mismatched_payloads_are_reported() {
    let dir = scratch("mismatch");
    let path = dir.join("mixed.mcap");
    let odom = auv_msgs::encode(&auv_msgs::nav_msgs::Odometry::default()).unwrap();
    let clock = auv_msgs::encode(&auv_msgs::rosgraph_msgs::Clock::default()).unwrap();
    let odom_text = auv_bag::types::schema_text("nav_msgs/msg/Odometry").unwrap();
    raw_mcap(
        &path,
        &[
            (
                "/proto",
                "foo.Bar",
                "protobuf",
                "syntax",
                vec![vec![1, 2, 3]],
            ),
            (
                "/odom",
                "nav_msgs/msg/Odometry",
                "ros2msg",
                &odom_text,
                vec![odom.clone(), clock, odom[..odom.len() / 2].to_vec()],
            ),
        ],
    );
    let reader = BagReader::open(&path).unwrap();
    let check = check_bag(&reader).unwrap();
    assert!(
        check.read.problems.iter().any(|p| matches!(
            p,
            Problem::UnknownSchemaEncoding { topic, encoding, .. } if topic == "/proto" && encoding == "protobuf"
        )),
        "{:?}",
        check.read.problems
    );
    assert_eq!(check.read.messages, 4, "raw messages are still read");
    assert_eq!(check.decoded, 1);
    assert_eq!(check.bad.len(), 2, "{:?}", check.bad);
    for bad in &check.bad {
        assert_eq!(bad.topic, "/odom");
        assert!(bad.location.starts_with("mixed.mcap@"), "{bad}");
    }
    assert_eq!(check.unknown_types.get("foo.Bar"), Some(&1));
}

#[test]
fn garbage_is_not_a_bag_and_does_not_panic() {
    let dir = scratch("garbage");
    let path = dir.join("garbage.mcap");
    std::fs::write(&path, b"definitely not an mcap file at all").unwrap();
    let (got, problems) = messages(&path);
    assert!(got.is_empty());
    assert!(
        matches!(problems[..], [Problem::BadMagic { .. }]),
        "{problems:?}"
    );
    // Valid magic, then a record claiming an absurd length.
    let mut data = b"\x89MCAP0\r\n".to_vec();
    data.push(0x05);
    data.extend_from_slice(&u64::MAX.to_le_bytes());
    std::fs::write(&path, &data).unwrap();
    let (got, problems) = messages(&path);
    assert!(got.is_empty());
    assert!(
        matches!(problems[0], Problem::Truncated { offset: 8, .. }),
        "{problems:?}"
    );
    // A chunk whose length is still the placeholder writers put there until they close
    // it: the writer was killed while the chunk was open.
    data[8] = 0x06;
    data.extend_from_slice(&[0u8; 40]);
    std::fs::write(&path, &data).unwrap();
    let (_, problems) = messages(&path);
    assert!(
        matches!(problems[0], Problem::OpenChunk { offset: 8, .. }),
        "{problems:?}"
    );
    assert!(problems[0].to_string().contains("still being written"));
}
