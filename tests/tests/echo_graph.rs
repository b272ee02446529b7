//! What a ROS user sees of our graphs: rclpy, with auv_msgs and cola2_msgs built by
//! colcon into the test venv (launch_scripts/build_overlay.sh), subscribes to every
//! topic the obstacle and pipeline graphs publish (tests/python/echo_graph.py), our own
//! types included, and decodes each message to the values the Rust side sent: those
//! bag_record recorded from the same publishers, decoded by auv_msgs.

use auv_bag::BagReader;
use auv_bag::types::{TypeVisitor, visit};
use auv_msgs::std_srvs::{Trigger, TriggerRequest};
use auv_msgs::{RosMessage, cdr};
use auv_tests::harness::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

/// Byte arrays longer than this are compared by length, sum and weighted sum.
const LONG: usize = 64;

/// A uint8 array reduced as echo_graph.py reduces it.
fn reduce(bytes: &[u64]) -> Value {
    let weighted: u64 = (bytes.iter().enumerate())
        .map(|(i, b)| b * (i as u64 % 65521 + 1))
        .sum();
    serde_json::json!({"len": bytes.len(), "sum": bytes.iter().sum::<u64>(), "weighted": weighted})
}

/// A decoded message as plain values, reduced as the Python side reduces them.
fn plain(v: Value) -> Value {
    match v {
        Value::Array(items) => {
            let bytes: Option<Vec<u64>> = (items.len() > LONG)
                .then(|| {
                    items
                        .iter()
                        .map(|x| x.as_u64().filter(|b| *b < 256))
                        .collect()
                })
                .flatten();
            match bytes {
                Some(b) => reduce(&b),
                None => Value::Array(items.into_iter().map(plain).collect()),
            }
        }
        Value::Object(m) => Value::Object(m.into_iter().map(|(k, v)| (k, plain(v))).collect()),
        other => other,
    }
}

/// Whether rclpy's `theirs` is our `ours`: numbers to the last few bits (JSON's
/// decimal round trip), a non-finite float (serde_json's null) as its name.
fn same(ours: &Value, theirs: &Value) -> bool {
    match (ours, theirs) {
        (Value::Null, Value::String(s)) => ["NaN", "inf", "-inf"].contains(&s.as_str()),
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
        }
        (Value::Bool(a), Value::Number(b)) => b.as_u64() == Some(u64::from(*a)),
        (Value::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(x, y))
        }
        (Value::Object(a), Value::Object(b)) => {
            a.len() == b.len() && a.iter().all(|(k, x)| b.get(k).is_some_and(|y| same(x, y)))
        }
        (a, b) => a == b,
    }
}

struct Plain<'a>(&'a [u8]);

impl TypeVisitor for Plain<'_> {
    type Output = Value;
    fn visit<M: RosMessage>(self) -> Value {
        let m: M = cdr::decode(self.0).expect("a recorded message decodes");
        plain(serde_json::to_value(m).expect("a message is plain data"))
    }
}

/// Each topic's type and messages in the bag, as plain values.
fn recorded(bag: &Path) -> BTreeMap<String, (String, Vec<Value>)> {
    let mut out: BTreeMap<String, (String, Vec<Value>)> = BTreeMap::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if let Some(v) = visit(m.type_name(), Plain(m.data)) {
                let entry = out.entry(m.topic().to_owned()).or_default();
                entry.0 = m.type_name().to_owned();
                entry.1.push(v);
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    out
}

/// Runs `nodes` (girona_sim last) for `seconds` in the private namespace with
/// bag_record -a and echo_graph.py; checks that rclpy decoded every message it got
/// of every recorded topic to a recorded message, in order, and returns the topics
/// it saw with their message counts.
fn echo(nodes: &[(&str, Vec<String>)], seconds: u64) -> BTreeMap<String, usize> {
    require_private_netns();
    let domain = fresh_domain();
    let dir = std::env::temp_dir().join(format!("auv_echo_{}_{domain}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (bag, json) = (dir.join("bag"), dir.join("echo.json"));
    let recorder = Guard::spawn(
        "bag_record",
        ros_command(workspace_binary("bag_record"), domain)
            .args(["-a", "--stats-period", "0", "-o"])
            .arg(&bag),
    );
    let mut python = ros_command(venv_python(), domain);
    python
        .arg(repo_root().join("tests/python/echo_graph.py"))
        .arg((seconds + 4).to_string())
        .arg(&json);
    let echo = Guard::spawn("echo_graph.py", &mut python);
    std::thread::sleep(Duration::from_secs(2));
    let running: Vec<_> = nodes
        .iter()
        .map(|(n, p)| spawn_node(n, domain, p))
        .collect();
    // The start's RESET went out before its subscribers matched: a second episode
    // starts once everyone has, so episode/events has a message for both sides.
    std::thread::sleep(Duration::from_secs(seconds / 2));
    reset_episode(domain);
    let out = echo.wait(Duration::from_secs(seconds + 60));
    let counts = json_summary("echo_graph.py", &out);
    for guard in running.into_iter().rev() {
        guard.interrupt(Duration::from_secs(10));
    }
    let recorded_out = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded_out.status.success(),
        "{}",
        describe("bag_record", &recorded_out)
    );
    let theirs: BTreeMap<String, Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let ours = recorded(&bag);
    let mut seen = BTreeMap::new();
    for (topic, (type_name, messages)) in &ours {
        let got = theirs.get(topic).unwrap_or_else(|| {
            panic!("rclpy did not subscribe to {topic} ({type_name}); it saw {counts}")
        });
        assert_eq!(got["type"].as_str(), Some(type_name.as_str()), "{topic}");
        let got = got["messages"].as_array().unwrap();
        // rclpy and the recorder joined at their own times (rclpy left first): after
        // the first message both got, rclpy's are recorded ones, in order.
        let first = got.iter().position(|m| messages.iter().any(|r| same(r, m)));
        let first = first.unwrap_or_else(|| panic!("{topic}: no message of rclpy's was recorded"));
        assert!(
            first <= got.len() / 2,
            "{topic}: rclpy's first {first} messages were not recorded"
        );
        let mut next = 0;
        for (i, m) in got.iter().enumerate().skip(first) {
            let at = messages[next..].iter().position(|r| same(r, m));
            let at = at.unwrap_or_else(|| {
                panic!(
                    "{topic} ({type_name}): rclpy's message {i} of {} is not among the \
                     recorded ones after {next}:\n{m}\nrecorded there: {}",
                    got.len(),
                    messages.get(next).map_or("none".into(), |r| r.to_string())
                )
            });
            next += at + 1;
        }
        seen.insert(topic.clone(), got.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("rclpy decoded, per topic: {seen:?}");
    seen
}

/// Calls girona_sim's ~/reset.
fn reset_episode(domain: u16) {
    let mut node = test_node("echo_reset", domain);
    let mut client = (node.service_client::<Trigger>("/girona500/girona_sim/reset")).unwrap();
    let n = &node;
    let answer = n
        .run_until_stopped(async {
            client.wait_for_service(n, Duration::from_secs(20)).await?;
            client
                .call(TriggerRequest::default(), Duration::from_secs(10))
                .await
        })
        .expect("the test node runs");
    match answer {
        Ok(a) => assert!(a.success, "girona_sim's ~/reset: {}", a.message),
        Err(e) => panic!("girona_sim's ~/reset: {e}"),
    }
}

/// Asserts rclpy decoded at least one message on each of `topics`.
fn assert_seen(seen: &BTreeMap<String, usize>, topics: &[&str]) {
    for topic in topics {
        assert!(
            seen.get(*topic).is_some_and(|n| *n > 0),
            "{topic}: {seen:?}"
        );
    }
}

fn scenario(name: &str) -> String {
    format!(
        "scenario:={}",
        repo_root().join("scenarios").join(name).display()
    )
}

fn model(name: &str) -> String {
    format!(
        "model:={}",
        repo_root().join("nodes/policy/models").join(name).display()
    )
}

#[test]
fn rclpy_decodes_every_topic_of_the_obstacle_graph_on_both_interfaces() {
    let s = scenario("maze_simple.yaml");
    let seen = echo(
        &[
            ("sonar_publisher", vec![s.clone()]),
            ("reward_node", vec!["mode:=obstacle".into()]),
            ("policy_node", vec![model("obstacle.onnx")]),
            ("girona_sim", vec![s.clone()]),
        ],
        6,
    );
    assert_seen(
        &seen,
        &[
            "/clock",
            "/tf",
            "/girona500/ground_truth/odometry",
            "/girona500/dvl/twist",
            "/girona500/imu/data",
            "/girona500/pressure",
            "/girona500/sonar/scan",
            "/girona500/thrusters/setpoints",
            "/girona500/policy/step",
            "/girona500/reward",
            "/girona500/episode/events",
        ],
    );
    let cola2 = || "interface:=cola2".to_owned();
    let seen = echo(
        &[
            ("sonar_publisher", vec![s.clone()]),
            ("reward_node", vec!["mode:=obstacle".into(), cola2()]),
            (
                "policy_node",
                vec![
                    model("obstacle.onnx"),
                    cola2(),
                    "output:=cola2_setpoints".into(),
                ],
            ),
            ("girona_sim", vec![s, cola2()]),
        ],
        6,
    );
    assert_seen(
        &seen,
        &[
            "/girona500/navigator/navigation",
            "/girona500/controller/thruster_setpoints",
        ],
    );
}

#[test]
fn rclpy_decodes_every_topic_of_the_pipeline_graph() {
    let s = scenario("pipeline_straight.yaml");
    let seen = echo(
        &[
            ("camera_publisher", vec![s.clone()]),
            ("reward_node", vec!["mode:=pipeline".into()]),
            ("policy_node", vec![model("pipeline.onnx")]),
            ("girona_sim", vec![s]),
        ],
        6,
    );
    assert_seen(
        &seen,
        &[
            "/girona500/camera/image_raw",
            "/girona500/camera/camera_info",
            "/girona500/hough/center_line",
            "/girona500/reward",
            "/girona500/policy/step",
        ],
    );
}
