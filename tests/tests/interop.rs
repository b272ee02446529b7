//! Live interop between our runtime and rclpy (Jazzy wheels, Fast DDS), both ways,
//! in separate processes inside the private network namespace of launch_scripts/test.sh.
//! Each test prints the figures it measured (frames, latency) for the issue notes.

use auv_tests::harness::*;
use serde_json::Value;
use std::time::Duration;

const PROBE: &str = env!("CARGO_BIN_EXE_interop_probe");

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
    let sent = json_summary("interop_probe publish", &tx.wait(Duration::from_secs(60)));
    let got = json_summary("rclpy receiver", &rx.wait(Duration::from_secs(90)));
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
    let sent = json_summary("rclpy sender", &tx.wait(Duration::from_secs(60)));
    let got = json_summary("interop_probe subscribe", &rx.wait(Duration::from_secs(60)));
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
    let g = json_summary("rclpy graph", &graph.wait(Duration::from_secs(90)));
    eprintln!("rclpy graph view: {g}");
    assert_eq!(g["node_found"], true, "nodes seen: {}", g["nodes"]);
    assert_eq!(
        g["topics"]["/test/heartbeat"],
        serde_json::json!(["std_msgs/msg/UInt32"])
    );
    // Off sim time a node does not subscribe to /clock, as in rclcpp and rclpy.
    assert!(
        g["topics"].get("/clock").is_none(),
        "/clock listed: {}",
        g["topics"]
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
    let summary = json_summary("interop_probe serve", &out);
    assert_eq!(
        summary["count"], 11,
        "the node did not see the value rclpy set"
    );
}

fn ping_pong(domain: u16, pinger: &mut std::process::Command) -> Value {
    let pong = Guard::spawn("interop_probe pong", &mut probe(domain, "pong", &[]));
    let result = json_summary(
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
    let followed = json_summary(
        "interop_probe follow_clock",
        &follower.wait(Duration::from_secs(60)),
    );
    let published = json_summary("rclpy clock", &clock.wait(Duration::from_secs(60)));
    // One type on /clock: the released ros2-client also subscribed it as
    // builtin_interfaces/Time, so ROS 2 tools saw two (vendor/ros2-client/PATCHED.md).
    assert_eq!(
        published["clock_types"],
        serde_json::json!(["rosgraph_msgs/msg/Clock"])
    );
    assert_eq!(followed["sim"], true);
    let now = followed["now_ns"].as_i64().unwrap();
    assert!(
        (3_000_000_000..=5_000_000_000).contains(&now),
        "sim time {now} ns"
    );
}

/// The replies a Trigger client got, as `[success, message]` pairs, must be
/// `call 1..=count` in order, all successful.
fn assert_trigger_replies(replies: &Value, count: usize) {
    let expected: Vec<Value> = (1..=count)
        .map(|k| serde_json::json!([true, format!("call {k}")]))
        .collect();
    assert_eq!(replies, &Value::Array(expected), "wrong replies");
}

#[test]
fn rclpy_calls_rust_trigger_server() {
    require_private_netns();
    let domain = fresh_domain();
    let count = 50;
    let server = Guard::spawn(
        "interop_probe trigger_server",
        &mut probe(
            domain,
            "trigger_server",
            &["-p", &format!("count:={count}"), "-p", "wait_s:=60.0"],
        ),
    );
    let client = Guard::spawn(
        "rclpy trigger",
        &mut python(
            domain,
            &["trigger", &count.to_string(), "/interop_probe/trigger"],
        ),
    );
    let called = json_summary("rclpy trigger", &client.wait(Duration::from_secs(90)));
    let served = json_summary(
        "interop_probe trigger_server",
        &server.wait(Duration::from_secs(30)),
    );
    let mut timings = called.clone();
    timings.as_object_mut().unwrap().remove("replies");
    eprintln!("rclpy -> Rust Trigger server: client {timings}; server {served}");
    assert_eq!(called["lost"], 0, "{called}");
    assert_trigger_replies(&called["replies"], count);
    assert_eq!(served["served"], count);
    assert_eq!(served["service"], "/interop_probe/trigger");
    assert_eq!(
        called["types"],
        serde_json::json!(["std_srvs/srv/Trigger"]),
        "type rclpy lists for the service"
    );
}

/// Rust client against a Rust server that polls once per millisecond (the
/// simulator's pattern), then against an rclpy server.
#[test]
fn rust_client_calls_polling_rust_server_and_rclpy_server() {
    require_private_netns();
    let count = 50;
    let client_args = |target: &str| {
        vec![
            "-r".to_owned(),
            "__node:=trigger_client".to_owned(),
            "-r".to_owned(),
            format!("trigger:={target}"),
            "-p".to_owned(),
            format!("count:={count}"),
            "-p".to_owned(),
            "wait_s:=30.0".to_owned(),
        ]
    };
    let run_client = |domain: u16, target: &str| {
        let args = client_args(target);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let client = Guard::spawn(
            "interop_probe trigger_client",
            &mut probe(domain, "trigger_client", &args),
        );
        json_summary(
            "interop_probe trigger_client",
            &client.wait(Duration::from_secs(60)),
        )
    };

    let domain = fresh_domain();
    let server = Guard::spawn(
        "interop_probe trigger_server poll",
        &mut probe(
            domain,
            "trigger_server",
            &[
                "-p",
                &format!("count:={count}"),
                "-p",
                "poll:=true",
                "-p",
                "wait_s:=60.0",
            ],
        ),
    );
    let rust = run_client(domain, "/interop_probe/trigger");
    let served = json_summary(
        "interop_probe trigger_server poll",
        &server.wait(Duration::from_secs(30)),
    );
    eprintln!("Rust -> Rust (polling) Trigger: client {rust}; server {served}");
    assert_eq!(rust["bad"], serde_json::json!([]), "{rust}");
    assert_eq!(rust["calls"], count);
    assert_eq!(rust["service"], "/interop_probe/trigger");
    assert_eq!(served["served"], count);
    assert_eq!(served["poll"], true);

    let domain = fresh_domain();
    let py_server = Guard::spawn(
        "rclpy trigger_server",
        &mut python(domain, &["trigger_server", &count.to_string()]),
    );
    let py = run_client(domain, "/interop_rclpy/trigger");
    let py_served = json_summary(
        "rclpy trigger_server",
        &py_server.wait(Duration::from_secs(30)),
    );
    eprintln!("Rust -> rclpy Trigger: client {py}; server {py_served}");
    assert_eq!(py["bad"], serde_json::json!([]), "{py}");
    assert_eq!(py["calls"], count);
    assert_eq!(py_served["served"], count);
}

/// Without a server, waiting and calling fail with errors naming the service, in
/// about the time allowed, rather than hanging.
#[test]
fn service_calls_without_server_fail_in_time_naming_the_service() {
    require_private_netns();
    let cases = [
        (
            "wait_s:=1.0",
            "service /nobody/trigger: no server matched within 1.0 s",
        ),
        (
            "wait_s:=0.0",
            "service /nobody/trigger: no response within 0.5 s",
        ),
    ];
    for (wait, needle) in cases {
        let domain = fresh_domain();
        let started = std::time::Instant::now();
        let client = Guard::spawn(
            "interop_probe trigger_client",
            &mut probe(
                domain,
                "trigger_client",
                &[
                    "-r",
                    "trigger:=/nobody/trigger",
                    "-p",
                    wait,
                    "-p",
                    "call_timeout_s:=0.5",
                ],
            ),
        );
        let out = client.wait(Duration::from_secs(20));
        let elapsed = started.elapsed();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "{}",
            describe("trigger_client", &out)
        );
        assert!(
            stderr.contains(needle),
            "expected {needle:?}\n{}",
            describe("trigger_client", &out)
        );
        eprintln!("{wait}: failed after {elapsed:?} with {needle:?}");
        assert!(elapsed < Duration::from_secs(10), "took {elapsed:?}");
    }
}
