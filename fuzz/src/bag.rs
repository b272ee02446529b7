//! Bags from elsewhere: MCAP files (records, chunks, zstd and lz4 compression,
//! summaries) read and every message of a known type decoded, as `bag_info --check`
//! and the trainer do; and the YAML beside them (metadata.yaml, QoS profiles).

use auv_bag::{BagReader, BagWriter, Compression, QosProfile, TopicSpec, WriterOptions};
use auv_msgs::auv::{EpisodeEvent, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::std_msgs::Header;
use std::sync::atomic::{AtomicU64, Ordering};

/// Accepted: every message read and decoded, no damage found.
pub fn run_mcap(data: &[u8]) -> bool {
    let path = crate::scratch_file("bag", "mcap", data);
    BagReader::open(&path)
        .and_then(|reader| auv_bag::check_bag(&reader))
        .is_ok_and(|report| report.is_clean())
}

/// First byte even: metadata.yaml; odd: a QoS profile list (as metadata.yaml's
/// offered_qos_profiles and `bag_play --qos-profile-overrides-path` hold).
pub fn run_yaml(data: &[u8]) -> bool {
    let Some((&selector, text)) = data.split_first() else {
        return false;
    };
    let Ok(text) = std::str::from_utf8(text) else {
        return false;
    };
    if selector % 2 == 0 {
        let Ok(metadata) = auv_bag::BagMetadata::from_yaml(text) else {
            return false;
        };
        let again = metadata.to_yaml().expect("parsed metadata writes");
        auv_bag::BagMetadata::from_yaml(&again)
            .unwrap_or_else(|e| panic!("metadata we wrote does not parse: {e}\n{again}"));
        true
    } else if let Ok(profiles) = auv_bag::qos::from_yaml_string(text) {
        let again = auv_bag::qos::to_yaml_string(&profiles);
        let reread = auv_bag::qos::from_yaml_string(&again)
            .unwrap_or_else(|e| panic!("QoS profiles we wrote do not parse: {e}\n{again}"));
        assert_eq!(reread, profiles, "QoS profiles change across a round trip");
        true
    } else {
        false
    }
}

/// Small bags, one per compression, 20 rewards and 3 events each in chunks of 600
/// bytes: records, chunks, message indexes and a summary section to mutate. Each
/// bag's (.mcap file, metadata.yaml).
fn bags() -> Vec<(Vec<u8>, Vec<u8>)> {
    static CALLS: AtomicU64 = AtomicU64::new(0);
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("auv_fuzz_seeds_{}_{call}", std::process::id()));
    let header = |i: u64| Header::new(Time::from_nanos(i as i64 * 100_000_000), "world");
    let bags = [Compression::None, Compression::Zstd, Compression::Lz4]
        .into_iter()
        .enumerate()
        .map(|(k, compression)| {
            let bag = dir.join(format!("bag{k}"));
            let options = WriterOptions {
                compression,
                chunk_size_bytes: 600,
                ..Default::default()
            };
            let mut w = BagWriter::create(&bag, options).expect("create a seed bag");
            let reward = w
                .add_topic(TopicSpec::known("/girona500/reward", "auv_msgs/msg/Reward"))
                .expect("add a topic");
            let events = w
                .add_topic(TopicSpec::known(
                    "/girona500/episode/events",
                    "auv_msgs/msg/EpisodeEvent",
                ))
                .expect("add a topic");
            for i in 0..20u64 {
                let r = Reward {
                    header: header(i),
                    total: i as f64,
                    terms: vec![],
                };
                w.write(
                    reward,
                    i * 1000,
                    i * 1000,
                    &cdr::encode(&r).expect("encodes"),
                )
                .expect("write");
                if i % 7 == 0 {
                    let e = EpisodeEvent {
                        header: header(i),
                        kind: EpisodeEvent::RESET,
                        waypoint_index: 0,
                        episode_id: i as u32,
                    };
                    w.write(
                        events,
                        i * 1000,
                        i * 1000,
                        &cdr::encode(&e).expect("encodes"),
                    )
                    .expect("write");
                }
            }
            w.finish().expect("finish a seed bag");
            let reader = BagReader::open(&bag).expect("open a seed bag");
            let mcap = std::fs::read(&reader.files()[0]).expect("read a seed bag");
            let metadata =
                std::fs::read(bag.join(auv_bag::metadata::FILE_NAME)).expect("read metadata.yaml");
            (mcap, metadata)
        })
        .collect();
    std::fs::remove_dir_all(&dir).expect("remove the seed bags");
    bags
}

pub fn mcap_seeds() -> Vec<Vec<u8>> {
    bags().into_iter().map(|(mcap, _)| mcap).collect()
}

pub fn yaml_seeds() -> Vec<Vec<u8>> {
    let with = |selector: u8, text: &[u8]| [&[selector][..], text].concat();
    let (_, metadata) = bags().swap_remove(0);
    let qos = auv_bag::qos::to_yaml_string(&[QosProfile::publisher_default()]);
    vec![with(0, &metadata), with(1, qos.as_bytes())]
}
