//! Independent readers on our bags and our reader on another writer's bag: the Python
//! `mcap` + `mcap-ros2-support` reader and `rosbags` (through metadata.yaml) decode
//! every message of sample bags we write, each field checked
//! (tests/python/bag_sample.py), under each compression and split; and a bag written
//! by `rosbags` reads back here with the values it was given.

mod common;

use auv_bag::sample::{self, LATENCY_NS, PERIOD_NS, START_NS};
use auv_bag::{BagReader, Compression, WriterOptions, check_bag};
use auv_msgs::{nav_msgs::Odometry, sensor_msgs::Image, std_msgs::Float64MultiArray};
use auv_tests::harness::{describe, repo_root, venv_python};
use common::*;
use std::ops::ControlFlow;
use std::path::Path;

const STEPS: u64 = 25;

fn python(script: &str, args: &[&str]) -> String {
    let out = std::process::Command::new(venv_python())
        .arg(repo_root().join("tests/python").join(script))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", describe(script, &out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn both_readers(bag: &Path) {
    let steps = STEPS.to_string();
    let bag = bag.to_str().unwrap();
    let mcap = python("bag_read_mcap.py", &[bag, &steps]);
    assert!(mcap.contains("\"reader\": \"mcap\""), "{mcap}");
    let rosbags = python("bag_read_rosbags.py", &[bag, &steps]);
    assert!(rosbags.contains("\"reader\": \"rosbags\""), "{rosbags}");
}

#[test]
fn python_readers_decode_every_message_under_each_compression() {
    for compression in [Compression::None, Compression::Zstd, Compression::Lz4] {
        let bag = scratch(&format!("py_{compression:?}")).join("sample");
        let options = WriterOptions {
            compression,
            chunk_size_bytes: 2048,
            ..Default::default()
        };
        sample::write_sample_bag(&bag, options, STEPS).unwrap();
        both_readers(&bag);
    }
}

#[test]
fn python_readers_follow_a_split_bag() {
    let bag = scratch("py_split").join("split");
    let options = WriterOptions {
        split_duration_ns: Some(1_000_000_000),
        ..Default::default()
    };
    let meta = sample::write_sample_bag(&bag, options, STEPS).unwrap();
    assert!(meta.files.len() >= 2);
    both_readers(&bag);
}

#[test]
fn reads_a_bag_written_by_rosbags() {
    let bag = scratch("from_rosbags").join("rosbags_bag");
    python(
        "bag_write_rosbags.py",
        &[bag.to_str().unwrap(), &STEPS.to_string()],
    );
    let reader = BagReader::open(&bag).unwrap();
    assert_eq!(reader.metadata().unwrap().version, 9);
    let mut seen = 0;
    let report = reader
        .read(|m| {
            let i = (m.log_time_ns - START_NS - LATENCY_NS) / PERIOD_NS;
            let ours = sample::step(i).unwrap();
            let (_, _, want) = ours.iter().find(|(t, _, _)| *t == m.topic()).unwrap();
            match m.type_name() {
                "nav_msgs/msg/Odometry" => assert_eq!(
                    auv_msgs::decode::<Odometry>(m.data).unwrap(),
                    auv_msgs::decode::<Odometry>(want).unwrap()
                ),
                "std_msgs/msg/Float64MultiArray" => assert_eq!(
                    auv_msgs::decode::<Float64MultiArray>(m.data).unwrap(),
                    auv_msgs::decode::<Float64MultiArray>(want).unwrap()
                ),
                "sensor_msgs/msg/Image" => assert_eq!(
                    auv_msgs::decode::<Image>(m.data).unwrap(),
                    auv_msgs::decode::<Image>(want).unwrap()
                ),
                other => panic!("unexpected type {other}"),
            }
            seen += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    assert_eq!(seen, 3 * STEPS);
    let check = check_bag(&reader).unwrap();
    assert!(check.is_clean(), "{check:?}");
    assert_eq!(check.decoded, 3 * STEPS);
}

#[test]
fn latency_per_node_from_a_recorded_graph() {
    // The sample bag of the closed loop in lockstep: every hop is under a few ms.
    let bag = repo_root().join("bags/obstacle_stochastic");
    let text = python("bag_latency.py", &[bag.to_str().unwrap()]);
    for hop in [
        "sonar_publisher",
        "policy_node",
        "reward_node",
        "end to end",
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(hop))
            .unwrap_or_else(|| panic!("no {hop} line in\n{text}"));
        let median: f64 = line
            .split("median ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no median in {line}"));
        assert!(median > 0.0 && median < 20.0, "{line}");
        assert!(line.contains("over 2221 steps"), "{line}");
    }
}
