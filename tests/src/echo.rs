//! rclpy as a ROS user's `ros2 topic echo` (tests/python/echo_graph.py, with the test
//! venv where build_overlay.sh built auv_msgs, cola2_msgs and tf2_msgs), and the check
//! that what it decoded is what the Rust side sent: the messages bag_record recorded
//! from the same publishers, decoded by auv_msgs.

use crate::harness::{Guard, json_summary, repo_root, ros_command, venv_python};
use auv_bag::BagReader;
use auv_bag::types::{TypeVisitor, visit};
use auv_msgs::{RosMessage, cdr};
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
pub fn recorded(bag: &Path) -> BTreeMap<String, (String, Vec<Value>)> {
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

/// Starts echo_graph.py on `domain`: for `seconds` (0: until [`finish`] interrupts
/// it) it echoes every topic, or only `topics` when some are named, into `json`.
pub fn start(domain: u16, seconds: u64, json: &Path, topics: &[&str]) -> Guard {
    let mut python = ros_command(venv_python(), domain);
    python
        .arg(repo_root().join("tests/python/echo_graph.py"))
        .arg(seconds.to_string())
        .arg(json)
        .args(topics);
    Guard::spawn("echo_graph.py", &mut python)
}

/// Waits for echo_graph.py to end (interrupting it first when it runs until told),
/// and returns what it decoded: topic -> {"type", "messages"}.
pub fn finish(
    echo: Guard,
    json: &Path,
    interrupt: bool,
    timeout: Duration,
) -> BTreeMap<String, Value> {
    let out = match interrupt {
        true => echo.interrupt(timeout),
        false => echo.wait(timeout),
    };
    let counts = json_summary("echo_graph.py", &out);
    eprintln!("echo_graph.py got, per topic: {counts}");
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

/// Checks that rclpy decoded every message it got of every topic of `ours` (the bag
/// of the same publishers) to a recorded message, in order; returns the topics with
/// rclpy's message counts.
pub fn assert_decoded_as_recorded(
    ours: &BTreeMap<String, (String, Vec<Value>)>,
    theirs: &BTreeMap<String, Value>,
) -> BTreeMap<String, usize> {
    let mut seen = BTreeMap::new();
    for (topic, (type_name, messages)) in ours {
        let got = theirs.get(topic).unwrap_or_else(|| {
            let topics: Vec<_> = theirs.keys().collect();
            panic!("rclpy did not subscribe to {topic} ({type_name}); it saw {topics:?}")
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
    eprintln!("rclpy decoded, per topic: {seen:?}");
    seen
}
