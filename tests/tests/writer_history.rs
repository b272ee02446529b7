//! A reliable, transient-local publisher nobody subscribes to keeps its history depth
//! and no more. Every node publishes one (/rosout, where its log lines go), and
//! rustdds 0.15.1 trimmed only volatile writers without readers: a transient-local one
//! kept every sample up to its 8192-sample resource limit, waiting for
//! acknowledgements no reader would send. girona_sim, which logs every episode event,
//! grew by about 0.2 MB a minute through a 30-minute soak.

use auv_msgs::std_msgs::Float64MultiArray;
use auv_runtime::qos;
use auv_tests::harness::{fresh_domain, require_private_netns, test_node, wait_for};
use std::time::Duration;

/// Resident memory of this process, bytes.
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("read /proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .expect("resident pages in /proc/self/statm");
    pages * 4096
}

#[test]
fn a_latched_publisher_without_subscribers_keeps_only_its_history() {
    require_private_netns();
    const SENT: usize = 8000;
    const PAYLOAD: usize = 128; // doubles: 1 KiB per message
    let mut node = test_node("history_probe", fresh_domain());
    let publisher = node
        .publisher::<Float64MultiArray>("unheard", qos::latched())
        .unwrap();
    let message = |k: usize| Float64MultiArray::vector("k", vec![k as f64; PAYLOAD]);
    // Warm up the allocator and the writer first, then measure the rest.
    for k in 0..100 {
        publisher.publish(message(k)).unwrap();
    }
    wait_for(&node, Duration::from_millis(500), || false);
    let before = rss_bytes();
    for k in 0..SENT {
        publisher.publish(message(k)).unwrap();
    }
    wait_for(&node, Duration::from_millis(500), || false);
    let grown = rss_bytes().saturating_sub(before);
    // Keeping them all would take 8 MB (8000 x 1 KiB) and more with its bookkeeping.
    assert!(
        grown < 3 << 20,
        "RSS grew {:.1} MB over {SENT} unheard 1 KiB messages",
        grown as f64 / (1 << 20) as f64
    );
}
