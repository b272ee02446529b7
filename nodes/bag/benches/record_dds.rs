//! Recording throughput over DDS: this process publishes 640x480 rgb8 images (a
//! camera's frames), bag_record records them, and the bag is read back. At 30 Hz and
//! as fast as the publisher can go, with none/zstd/lz4 chunks: messages sent and
//! recorded, dropped (from the writers' sequence numbers, as bag_record counts them),
//! and MB/s written. Runs inside the private network namespace:
//! `launch_scripts/bench_record.sh`.

use auv_bag::BagReader;
use auv_msgs::sensor_msgs::Image;
use auv_runtime::qos;
use auv_tests::harness::*;
use auv_tests::payloads;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

const TOPIC: &str = "/girona500/camera/image_raw";

/// One run: publish for `seconds` at `rate_hz` (None: flat out), record with
/// `compression`. Returns (sent, recorded, bytes recorded, dropped, seconds).
fn run(compression: &str, rate_hz: Option<f64>, seconds: f64) -> (u64, u64, u64, u64, f64) {
    let domain = fresh_domain();
    let dir =
        std::env::temp_dir().join(format!("auv_bench_record_{}_{domain}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bag = dir.join("bag");
    let mut node = test_node("bench_camera", domain);
    let images = node
        .publisher::<Image>("camera/image_raw", qos::reliable(5))
        .unwrap();
    let mut cmd = ros_command(workspace_binary("bag_record"), domain);
    cmd.arg("-o")
        .arg(&bag)
        .arg(TOPIC)
        .args(["--compression", compression, "--stats-period", "0"]);
    let recorder = Guard::spawn("bag_record", &mut cmd);
    assert!(
        wait_for(&node, Duration::from_secs(20), || images
            .subscription_count(&node)
            > 0),
        "bag_record did not subscribe"
    );
    let frames: Vec<Image> = (0..8).map(|k| payloads::image(k, 640, 480)).collect();
    let start = Instant::now();
    let mut sent = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        images
            .publish(frames[sent as usize % frames.len()].clone())
            .unwrap();
        sent += 1;
        if let Some(rate) = rate_hz {
            let next = Duration::from_secs_f64(sent as f64 / rate);
            if let Some(wait) = next.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    // Let the last messages arrive, then stop the recorder.
    wait_for(&node, Duration::from_millis(500), || false);
    let out = recorder.interrupt(Duration::from_secs(20));
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{}", describe("bag_record", &out));
    let dropped = log
        .lines()
        .rev()
        .find_map(|l| {
            let (_, rest) = l.split_once("files, ")?;
            rest.split_whitespace().next()?.parse::<u64>().ok()
        })
        .unwrap_or_else(|| panic!("no final line: {log}"));
    let (mut recorded, mut bytes) = (0u64, 0u64);
    BagReader::open(&bag)
        .unwrap()
        .read(|m| {
            recorded += 1;
            bytes += m.data.len() as u64;
            ControlFlow::Continue(())
        })
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (sent, recorded, bytes, dropped, elapsed)
}

fn main() {
    require_private_netns();
    let seconds = 5.0;
    println!("bag_record over DDS, 640x480 rgb8 images (921,654 B each), {seconds} s per run");
    println!(
        "{:>11} {:>6} {:>7} {:>9} {:>8} {:>9} {:>10}",
        "compression", "rate", "sent", "recorded", "dropped", "MB/s", "frames/s"
    );
    for compression in ["none", "zstd", "lz4"] {
        for rate in [Some(30.0), None] {
            let (sent, recorded, bytes, dropped, secs) = run(compression, rate, seconds);
            println!(
                "{:>11} {:>6} {:>7} {:>9} {:>8} {:>9.1} {:>10.1}",
                compression,
                rate.map_or("max".to_owned(), |r| format!("{r} Hz")),
                sent,
                recorded,
                dropped,
                bytes as f64 / 1e6 / secs,
                recorded as f64 / secs
            );
        }
    }
}
