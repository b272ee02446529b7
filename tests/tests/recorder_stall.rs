//! bag_record loses nothing on a reliable topic when it stalls. A publisher goes on at
//! about 2 kHz while the recorder is stopped (SIGSTOP) for half a second, then resumed.
//! The publisher's history covers the stall, so the middleware repairs what the
//! stopped process's socket dropped; the recorder must then take the burst before its
//! own history evicts any of it (rustdds evicts the oldest samples past the depth,
//! taken or not). The 30-minute soak lost runs of messages this way at depth 100.

use auv_bag::BagReader;
use auv_msgs::cdr;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_runtime::qos;
use auv_tests::harness::{
    Guard, describe, fresh_domain, require_private_netns, ros_command, test_node, wait_for,
    workspace_binary,
};
use std::ops::ControlFlow;
use std::path::Path;
use std::time::{Duration, Instant};

/// Messages published, and how many of them go out while the recorder is stopped.
const SENT: u32 = 3000;
const STOP_AT: u32 = 500;
const STOPPED: Duration = Duration::from_millis(500);
const PERIOD: Duration = Duration::from_micros(500);

/// The first value of every message in the bag, in log order.
fn recorded(bag: &Path) -> Vec<u32> {
    let mut values = Vec::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            let msg = cdr::decode::<Float64MultiArray>(m.data).unwrap();
            values.push(msg.data[0] as u32);
            ControlFlow::Continue(())
        })
        .unwrap();
    values
}

/// Records `SENT` messages through a stall with these bag_record options; the values
/// recorded and bag_record's output.
fn through_a_stall(options: &[&str]) -> (Vec<u32>, String) {
    let domain = fresh_domain();
    let bag = std::env::temp_dir().join(format!("auv_stall_{}_{domain}", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    let mut node = test_node("stall_probe", domain);
    // Deep enough to repair everything sent during the stall.
    let publisher = node
        .publisher::<Float64MultiArray>("stall/data", qos::reliable(SENT as usize))
        .unwrap();
    let recorder = Guard::spawn(
        "bag_record",
        ros_command(workspace_binary("bag_record"), domain)
            .arg("/girona500/stall/data")
            .arg("-o")
            .arg(&bag)
            .args(["--stats-period", "0"])
            .args(options),
    );
    assert!(
        wait_for(&node, Duration::from_secs(20), || publisher
            .subscription_count(&node)
            > 0),
        "bag_record never subscribed:\n{}",
        recorder.log()
    );
    // Discovery matched one way; give the recorder's side time to match too.
    std::thread::sleep(Duration::from_millis(500));
    let start = Instant::now();
    for k in 0..SENT {
        if k == STOP_AT {
            assert!(recorder.signal("STOP"), "kill -STOP bag_record failed");
        }
        if k == STOP_AT + (STOPPED.as_micros() / PERIOD.as_micros()) as u32 {
            assert!(recorder.signal("CONT"), "kill -CONT bag_record failed");
        }
        publisher
            .publish(Float64MultiArray::vector("k", vec![f64::from(k)]))
            .unwrap();
        let next = start + PERIOD * (k + 1);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    // Let the repairs and the last samples arrive (the node's executor answers them).
    wait_for(&node, Duration::from_secs(3), || false);
    let out = recorder.interrupt(Duration::from_secs(20));
    assert!(out.status.success(), "{}", describe("bag_record", &out));
    let values = recorded(&bag);
    let _ = std::fs::remove_dir_all(&bag);
    (values, String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_stalled_recorder_loses_nothing_on_a_reliable_topic() {
    require_private_netns();
    let (values, log) = through_a_stall(
        &std::env::var("AUV_STALL_OPTIONS")
            .unwrap_or_default()
            .split_whitespace()
            .collect::<Vec<_>>(),
    );
    let missing: Vec<u32> = (0..SENT).filter(|k| !values.contains(k)).collect();
    assert!(
        missing.is_empty(),
        "{} of {SENT} messages not recorded (first {:?}):\n{log}",
        missing.len(),
        &missing[..missing.len().min(10)]
    );
    assert_eq!(values.len(), SENT as usize, "duplicates:\n{log}");
    assert!(log.contains(" 0 dropped"), "{log}");
}
