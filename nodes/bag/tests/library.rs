//! The writer and reader against each other: every message back byte for byte, in
//! order, with its times, under each compression; splitting; metadata.yaml and the
//! rosbag2 layout of channels and schemas.

mod common;

use auv_bag::metadata::BagMetadata;
use auv_bag::sample::{self, LATENCY_NS, PERIOD_NS, START_NS};
use auv_bag::{BagReader, Compression, WriterOptions, types};
use common::*;
use std::ops::ControlFlow;

const STEPS: u64 = 40;

fn round_trip(compression: Compression) {
    let dir = scratch(&format!("round_trip_{compression:?}")).join("bag");
    let options = WriterOptions {
        compression,
        chunk_size_bytes: 4096,
        ..Default::default()
    };
    let meta = sample::write_sample_bag(&dir, options, STEPS).unwrap();
    let expected = sample_messages(STEPS);
    assert_eq!(meta.message_count, expected.len() as u64);

    let reader = BagReader::open(&dir).unwrap();
    let mut got = Vec::new();
    let report = reader
        .read(|m| {
            got.push((
                m.topic().to_owned(),
                m.data.to_vec(),
                m.log_time_ns,
                m.publish_time_ns,
            ));
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    assert_eq!(got.len(), expected.len());
    for (k, ((topic, data, log, publish), (want_topic, want_data))) in
        got.iter().zip(&expected).enumerate()
    {
        assert_eq!((topic, data), (want_topic, want_data), "message {k}");
        let i = (log - START_NS - LATENCY_NS) / PERIOD_NS;
        assert_eq!(*publish, START_NS + i * PERIOD_NS);
    }
    let name = match compression {
        Compression::None => "",
        Compression::Zstd => "zstd",
        Compression::Lz4 => "lz4",
    };
    assert_eq!(report.chunk_compression.keys().collect::<Vec<_>>(), [name]);
    assert!(report.chunk_compression[name] > 3, "{report:?}");
    assert_eq!(report.rosbag2_records, 1);
    assert_eq!(report.duration_ns(), (STEPS - 1) * PERIOD_NS);
}

#[test]
fn round_trip_uncompressed() {
    round_trip(Compression::None);
}

#[test]
fn round_trip_zstd() {
    round_trip(Compression::Zstd);
}

#[test]
fn round_trip_lz4() {
    round_trip(Compression::Lz4);
}

#[test]
fn channels_and_metadata_have_the_rosbag2_layout() {
    let dir = scratch("layout").join("layout");
    sample::write_sample_bag(&dir, WriterOptions::default(), 10).unwrap();
    let meta = BagMetadata::read_dir(&dir).unwrap();
    assert_eq!(meta.version, 9);
    assert_eq!(meta.storage_identifier, "mcap");
    assert_eq!(meta.ros_distro, "jazzy");
    assert_eq!(meta.relative_file_paths, ["layout_0.mcap"]);
    assert_eq!(meta.files[0].message_count, meta.message_count);
    assert_eq!(
        meta.starting_time.nanoseconds_since_epoch,
        START_NS + LATENCY_NS
    );
    let odom = meta
        .topics_with_message_count
        .iter()
        .find(|t| t.topic_metadata.name == "/girona500/ground_truth/odometry")
        .unwrap();
    assert_eq!(odom.message_count, 10);
    assert_eq!(odom.topic_metadata.type_name, "nav_msgs/msg/Odometry");
    assert_eq!(
        odom.topic_metadata.type_description_hash,
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"
    );

    let report = BagReader::open(&dir).unwrap().summarize().unwrap();
    for topic in &report.topics {
        assert_eq!(topic.message_encoding, "cdr");
        assert_eq!(topic.schema_encoding, "ros2msg");
        assert!(topic.type_hash.starts_with("RIHS01_"), "{topic:?}");
        assert_eq!(topic.offered_qos.len(), 1);
    }
    // The schema is auv_msgs' full text (root and every dependency).
    let mut schema = None;
    BagReader::open(&dir)
        .unwrap()
        .read(|m| {
            if m.topic() == "/girona500/ground_truth/odometry" {
                schema = Some(m.channel.schema_text.clone());
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    let schema = schema.unwrap();
    assert_eq!(schema, types::schema_text("nav_msgs/msg/Odometry").unwrap());
    assert!(schema.contains("MSG: geometry_msgs/PoseWithCovariance"));
}

#[test]
fn splits_by_size_and_by_duration() {
    for (name, options) in [
        (
            "by_size",
            WriterOptions {
                split_size_bytes: Some(8 * 1024),
                ..Default::default()
            },
        ),
        (
            "by_duration",
            WriterOptions {
                split_duration_ns: Some(1_000_000_000),
                ..Default::default()
            },
        ),
    ] {
        let dir = scratch(name).join("split");
        let meta = sample::write_sample_bag(&dir, options, STEPS).unwrap();
        assert!(
            meta.files.len() >= 3,
            "{name}: {:?}",
            meta.relative_file_paths
        );
        assert_eq!(
            meta.files.iter().map(|f| f.message_count).sum::<u64>(),
            meta.message_count
        );
        let expected = sample_messages(STEPS);
        let mut got = Vec::new();
        let report = BagReader::open(&dir)
            .unwrap()
            .read(|m| {
                got.push((m.topic().to_owned(), m.data.to_vec()));
                ControlFlow::Continue(())
            })
            .unwrap();
        assert!(report.problems.is_empty(), "{name}: {:?}", report.problems);
        assert_eq!(got, expected, "{name}");
        // Every file carries every topic seen so far and its own rosbag2 record.
        assert_eq!(report.rosbag2_records, meta.files.len());
        if name == "by_duration" {
            assert_eq!(meta.files[0].duration.nanoseconds, 9 * PERIOD_NS);
        }
    }
}

#[test]
fn refuses_an_existing_bag_and_finds_files_without_metadata() {
    let dir = scratch("exists").join("bag");
    sample::write_sample_bag(&dir, WriterOptions::default(), 3).unwrap();
    let again = sample::write_sample_bag(&dir, WriterOptions::default(), 3);
    assert!(
        matches!(again, Err(auv_bag::BagError::Exists(_))),
        "{again:?}"
    );
    std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
    let report = BagReader::open(&dir).unwrap().summarize().unwrap();
    assert_eq!(report.messages, sample_messages(3).len() as u64);
    let single = BagReader::open(&only_file(&dir))
        .unwrap()
        .summarize()
        .unwrap();
    assert_eq!(single.messages, report.messages);
    assert!(BagReader::open(&dir.join("nothing")).is_err());
}

#[test]
fn the_shipped_sample_bags_read_clean() {
    for (name, topic, at_least) in [
        (
            "obstacle_maze_simple",
            "/girona500/ground_truth/odometry",
            20,
        ),
        ("pipeline_straight", "/girona500/camera/image_raw", 15),
        ("pipeline_straight", "/girona500/reward", 15),
    ] {
        let bag = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../bags")
            .join(name);
        let reader = BagReader::open(&bag).unwrap();
        let check = auv_bag::check_bag(&reader).unwrap();
        assert!(check.is_clean(), "{name}: {check:?}");
        let meta = reader.metadata().unwrap();
        assert_eq!(meta.message_count, check.decoded, "{name}");
        let t = check.read.topics.iter().find(|t| t.name == topic).unwrap();
        assert!(t.count >= at_least, "{name}: {t:?}");
    }
}
