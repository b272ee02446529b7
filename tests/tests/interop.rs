//! Live interop between our runtime and rclpy (Jazzy wheels, Fast DDS), both ways,
//! in separate processes inside the private network namespace of launch_scripts/test.sh.
//! Each test prints the figures it measured (frames, latency) for the issue notes.

use auv_tests::harness::*;
use serde_json::Value;
use std::time::Duration;

const PROBE: &str = env!("CARGO_BIN_EXE_interop_probe");

fn json(name: &str, out: &std::process::Output) -> Value {
    assert!(out.status.success(), "{}", describe(name, out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{'));
    let line = line.unwrap_or_else(|| panic!("no JSON summary\n{}", describe(name, out)));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("bad JSON {line}: {e}"))
}

fn python(domain: u16, args: &[&str]) -> std::process::Command {
    let mut cmd = ros_command(venv_python(), domain);
    cmd.arg(repo_root().join("tests/python/interop_rclpy.py"))
        .args(args);
    cmd
}

fn probe(domain: u16, mode: &str, ros_args: &[&str]) -> std::process::Command {
    let mut cmd = ros_command(PROBE, domain);
    cmd.arg(mode).arg("--ros-args").args(ros_args);
    cmd
}

#[test]
fn rust_publishers_reach_rclpy_with_every_field_intact() {
    require_private_netns();
    let domain = fresh_domain();
    let count = 50;
    let rx = Guard::spawn(
        "rclpy receiver",
        &mut python(domain, &["receive", &count.to_string()]),
    );
    let tx = Guard::spawn(
        "interop_probe publish",
        &mut probe(
            domain,
            "publish",
            &["-p", &format!("count:={count}"), "-p", "rate_hz:=10.0"],
        ),
    );
    let sent = json("interop_probe publish", &tx.wait(Duration::from_secs(60)));
    let got = json("rclpy receiver", &rx.wait(Duration::from_secs(90)));
    eprintln!(
        "Rust -> rclpy, {} sent per topic at 10 Hz: {}",
        sent["sent"], got["topics"]
    );
    for (topic, stats) in got["topics"].as_object().unwrap() {
        let (received, ok) = (
            stats["received"].as_u64().unwrap(),
            stats["ok"].as_u64().unwrap(),
        );
        assert_eq!(
            ok, received,
            "{topic}: a received message had wrong values: {}",
            stats["bad"]
        );
        if topic.starts_with("camera/") {
            // Best effort (sensor data QoS): report losses, tolerate a few.
            assert!(
                received >= count * 9 / 10,
                "{topic}: only {received} of {count} frames"
            );
        } else {
            assert_eq!(received, count, "{topic}: reliable topic lost messages");
        }
    }
}

#[test]
fn rclpy_publishers_reach_rust_subscribers() {
    require_private_netns();
    let domain = fresh_domain();
    let rx = Guard::spawn(
        "interop_probe subscribe",
        &mut probe(
            domain,
            "subscribe",
            &["-p", "count:=30", "-p", "wait_s:=40.0"],
        ),
    );
    let tx = Guard::spawn("rclpy sender", &mut python(domain, &["send", "30"]));
    let sent = json("rclpy sender", &tx.wait(Duration::from_secs(60)));
    let got = json("interop_probe subscribe", &rx.wait(Duration::from_secs(60)));
    eprintln!("rclpy -> Rust: sent {sent}, received {got}");
    assert_eq!(
        got["bad"],
        serde_json::json!([]),
        "messages with wrong values"
    );
    assert_eq!(got["setpoints_ok"], 30);
    assert_eq!(got["twist_ok"], 30);
}

#[test]
fn rclpy_sees_namespaced_node_topics_params_and_logs() {
    require_private_netns();
    let domain = fresh_domain();
    let node = Guard::spawn(
        "interop_probe serve",
        &mut probe(domain, "serve", &["-r", "__ns:=/test", "-p", "count:=3"]),
    );
    let graph = Guard::spawn(
        "rclpy graph",
        &mut python(domain, &["graph", "/test/interop_probe"]),
    );
    let g = json("rclpy graph", &graph.wait(Duration::from_secs(90)));
    eprintln!("rclpy graph view: {g}");
    assert_eq!(g["node_found"], true, "nodes seen: {}", g["nodes"]);
    assert_eq!(
        g["topics"]["/test/heartbeat"],
        serde_json::json!(["std_msgs/msg/UInt32"])
    );
    for p in ["count", "rate_hz", "use_sim_time", "wait_s"] {
        assert!(
            g["parameters"].as_array().unwrap().iter().any(|n| n == p),
            "{p} not listed"
        );
    }
    assert_eq!(g["count"], 3, "-p count:=3 not visible to rclpy");
    assert_eq!(g["set_count"]["successful"], true, "{}", g["set_count"]);
    assert_eq!(g["count_after_set"], 11);
    assert_eq!(g["set_out_of_range"]["successful"], false);
    assert!(
        g["set_out_of_range"]["reason"]
            .as_str()
            .unwrap()
            .contains("outside"),
        "{}",
        g["set_out_of_range"]
    );
    assert_eq!(g["set_wrong_type"]["successful"], false);
    assert!(
        g["rosout_from_node"].as_u64().unwrap() > 0,
        "no /rosout messages from the node"
    );
    let out = node.interrupt(Duration::from_secs(10));
    let summary = json("interop_probe serve", &out);
    assert_eq!(
        summary["count"], 11,
        "the node did not see the value rclpy set"
    );
}

fn ping_pong(domain: u16, pinger: &mut std::process::Command) -> Value {
    let pong = Guard::spawn("interop_probe pong", &mut probe(domain, "pong", &[]));
    let result = json(
        "pinger",
        &Guard::spawn("pinger", pinger).wait(Duration::from_secs(60)),
    );
    drop(pong.interrupt(Duration::from_secs(10)));
    result
}

#[test]
fn ping_pong_latency_rust_rust_and_rust_rclpy() {
    require_private_netns();
    let domain = fresh_domain();
    let rust = ping_pong(domain, &mut probe(domain, "ping", &["-p", "count:=200"]));
    let domain = fresh_domain();
    let py = ping_pong(domain, &mut python(domain, &["ping", "200"]));
    eprintln!("round trip Rust<->Rust: {rust}");
    eprintln!("round trip rclpy<->Rust: {py}");
    for r in [&rust, &py] {
        assert_eq!(r["lost"], 0, "{r}");
        assert_eq!(r["n"], 200, "{r}");
    }
}

#[test]
fn sim_time_follows_rosgraph_clock_from_rclpy() {
    require_private_netns();
    let domain = fresh_domain();
    let follower = Guard::spawn(
        "interop_probe follow_clock",
        &mut probe(
            domain,
            "follow_clock",
            &["-p", "use_sim_time:=true", "-p", "count:=3"],
        ),
    );
    let clock = Guard::spawn("rclpy clock", &mut python(domain, &["clock", "5"]));
    let followed = json(
        "interop_probe follow_clock",
        &follower.wait(Duration::from_secs(60)),
    );
    json("rclpy clock", &clock.wait(Duration::from_secs(60)));
    assert_eq!(followed["sim"], true);
    let now = followed["now_ns"].as_i64().unwrap();
    assert!(
        (3_000_000_000..=5_000_000_000).contains(&now),
        "sim time {now} ns"
    );
}
