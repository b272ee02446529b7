//! Fault injection in the closed loop (private network namespace): girona_sim in real
//! time, sonar_publisher, reward_node and policy_node with the shipped model, and
//! bag_record recording all of it. Each node in turn is killed with SIGKILL (a crash:
//! no chance to clean up) and restarted while the others keep running:
//!
//! - policy_node: girona_sim zeroes the thrust within two control periods of the last
//!   command (its setpoint timeout, 0.2 s) and enables it again when the restarted
//!   policy's commands arrive;
//! - sonar_publisher: policy_node commands zero thrust once the scans are older than
//!   its input timeout, says why, and takes control again when they return;
//! - reward_node: rewards flow again after the restart;
//! - girona_sim: the policy holds zero thrust while it is gone and controls the
//!   restarted simulator (whose clock starts again from 0);
//! - bag_record, last: the bag it leaves is read back and reindexed.
//!
//! The measured delays are printed (`cargo test -- --nocapture`).

use auv_msgs::auv::Reward;
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_runtime::{RosNode, Subscriber, qos};
use auv_tests::harness::{
    Guard, fresh_domain, repo_root, require_private_netns, ros_command, test_node, workspace_binary,
};
use std::cell::Cell;
use std::path::Path;
use std::time::{Duration, Instant};

/// The graph's nodes, startable again by name.
struct Graph {
    domain: u16,
    scenario: String,
    model: String,
}

impl Graph {
    fn start(&self, name: &str) -> Guard {
        let params: Vec<String> = match name {
            "girona_sim" => vec![
                format!("scenario:={}", self.scenario),
                "seed:=1099511627776".into(),
                "mode:=realtime".into(),
            ],
            "sonar_publisher" => vec![
                format!("scenario:={}", self.scenario),
                "seed:=1099511627776".into(),
            ],
            "policy_node" => vec![format!("model:={}", self.model)],
            "reward_node" => vec!["mode:=obstacle".into()],
            other => panic!("no node {other}"),
        };
        let mut cmd = ros_command(workspace_binary(name), self.domain);
        cmd.arg("--ros-args");
        for p in params {
            cmd.args(["-p", &p]);
        }
        Guard::spawn(name, &mut cmd)
    }
}

/// The test's view of the graph: the setpoints and rewards it sees.
struct Probe {
    node: RosNode,
    setpoints: Subscriber<Float64MultiArray>,
    rewards: Subscriber<Reward>,
}

/// What the probe saw while waiting.
#[derive(Default)]
struct Seen {
    /// Latest setpoints.
    last: Option<Vec<f64>>,
    rewards: usize,
}

impl Probe {
    /// Polls until `ok(seen, elapsed)` holds or `timeout` passes; the time it took.
    fn until(&self, timeout: Duration, mut ok: impl FnMut(&Seen) -> bool) -> Option<Duration> {
        let start = Instant::now();
        let seen = Cell::new(Some(Seen::default()));
        let done = auv_tests::harness::wait_for(&self.node, timeout, || {
            let mut s = seen.take().expect("seen");
            while let Ok(Some(m)) = self.setpoints.try_recv() {
                s.last = Some(Setpoints::from_msg(&m).values);
            }
            while let Ok(Some(_)) = self.rewards.try_recv() {
                s.rewards += 1;
            }
            let r = ok(&s);
            seen.set(Some(s));
            r
        });
        done.then(|| start.elapsed())
    }
}

fn thrusting(s: &Seen) -> bool {
    s.last.as_ref().is_some_and(|v| v.iter().any(|x| *x != 0.0))
}

fn zero(s: &Seen) -> bool {
    s.last.as_ref().is_some_and(|v| v.iter().all(|x| *x == 0.0))
}

/// How often `text` is in `guard`'s log so far.
fn count(guard: &Guard, text: &str) -> usize {
    guard.log().matches(text).count()
}

/// Waits for `text` to be in `guard`'s log more than `before` times; the time it took.
fn log_shows(guard: &Guard, text: &str, before: usize, timeout: Duration) -> Option<Duration> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if count(guard, text) > before {
            return Some(start.elapsed());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

fn ms(d: Option<Duration>) -> String {
    d.map_or("never".into(), |d| format!("{} ms", d.as_millis()))
}

#[test]
fn each_node_killed_and_restarted_in_the_closed_loop() {
    require_private_netns();
    let root = repo_root();
    let g = Graph {
        domain: fresh_domain(),
        scenario: root
            .join("scenarios/maze_simple.yaml")
            .display()
            .to_string(),
        model: root
            .join("nodes/policy/models/obstacle.onnx")
            .display()
            .to_string(),
    };
    let bag = std::env::temp_dir().join(format!("auv_faults_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    let recorder = Guard::spawn(
        "bag_record",
        ros_command(workspace_binary("bag_record"), g.domain)
            .args(["-a", "-o"])
            .arg(&bag)
            .args(["--stats-period", "0"]),
    );
    let mut node = test_node("fault_probe", g.domain);
    let probe = Probe {
        setpoints: node
            .subscriber("thrusters/setpoints", qos::reliable(50))
            .unwrap(),
        rewards: node.subscriber("reward", qos::reliable(50)).unwrap(),
        node,
    };
    let mut sonar = g.start("sonar_publisher");
    let mut policy = g.start("policy_node");
    let mut reward = g.start("reward_node");
    let mut sim = g.start("girona_sim");
    let long = Duration::from_secs(20);
    let up = probe.until(long, thrusting);
    assert!(
        up.is_some(),
        "the policy never took control:\n{}",
        policy.log()
    );
    assert!(log_shows(&sim, "thrusters enabled", 0, long).is_some());
    // A few seconds of the loop before the first fault.
    std::thread::sleep(Duration::from_secs(2));
    let mut table = vec![format!("graph up, policy thrusting after {}", ms(up))];

    // policy_node crashes: the simulator's setpoint timeout zeroes the thrust.
    let (zeroed, enabled) = (
        count(&sim, "zero thrust until they return"),
        count(&sim, "thrusters enabled"),
    );
    policy.kill();
    let stale = log_shows(
        &sim,
        "zero thrust until they return",
        zeroed,
        Duration::from_secs(3),
    );
    assert!(
        stale.is_some(),
        "girona_sim kept the last command:\n{}",
        sim.log()
    );
    // Two control periods (0.2 s) after the last command, which came up to one period
    // before the kill, noticed at the next step: at most 0.4 s, measured 0.3-0.4 s;
    // the margin is for a loaded machine.
    assert!(
        stale.unwrap() < Duration::from_millis(600),
        "zero thrust {} after the kill",
        ms(stale)
    );
    policy = g.start("policy_node");
    let back = log_shows(&sim, "thrusters enabled", enabled, long);
    assert!(
        back.is_some(),
        "restarted policy_node not heard:\n{}",
        policy.log()
    );
    table.push(format!(
        "policy_node SIGKILL: girona_sim zero thrust after {}; restarted policy in control after {}",
        ms(stale),
        ms(back)
    ));

    // sonar_publisher crashes: policy_node's watchdog (input timeout 0.5 s).
    assert!(probe.until(long, thrusting).is_some());
    let usable = count(&policy, "inputs usable again");
    sonar.kill();
    let held = probe.until(Duration::from_secs(3), zero);
    assert!(
        held.is_some(),
        "policy_node kept thrusting:\n{}",
        policy.log()
    );
    assert!(
        policy.log().contains("zero thrust: /girona500/sonar/scan"),
        "{}",
        policy.log()
    );
    sonar = g.start("sonar_publisher");
    let resumed = probe.until(long, thrusting);
    assert!(
        resumed.is_some(),
        "no control after the scans returned:\n{}",
        policy.log()
    );
    assert!(
        count(&policy, "inputs usable again") > usable,
        "{}",
        policy.log()
    );
    table.push(format!(
        "sonar_publisher SIGKILL: policy_node zero thrust after {}; control again {} after the restart",
        ms(held),
        ms(resumed)
    ));

    // reward_node crashes: nothing else notices; rewards come back with it.
    reward.kill();
    reward = g.start("reward_node");
    let rewards = probe.until(long, |s| s.rewards >= 5);
    assert!(
        rewards.is_some(),
        "no rewards after the restart:\n{}",
        reward.log()
    );
    table.push(format!(
        "reward_node SIGKILL: rewards again {} after the restart",
        ms(rewards)
    ));

    // girona_sim crashes: every input of the policy goes stale; a new simulator (its
    // clock from 0 again) is controlled as the first one was.
    sim.kill();
    let held = probe.until(Duration::from_secs(3), zero);
    assert!(
        held.is_some(),
        "policy_node kept thrusting without a simulator"
    );
    sim = g.start("girona_sim");
    let resumed = probe.until(long, thrusting);
    assert!(
        resumed.is_some(),
        "no control of the new simulator:\n{}",
        policy.log()
    );
    table.push(format!(
        "girona_sim SIGKILL: policy_node zero thrust after {}; the new simulator controlled {} after its start",
        ms(held),
        ms(resumed)
    ));

    // bag_record crashes: what it wrote is readable and reindexable.
    let recorder_out = recorder.kill();
    let info = workspace_binary("bag_info");
    let reindex = std::process::Command::new(&info)
        .arg(&bag)
        .arg("--reindex")
        .output()
        .unwrap();
    assert!(
        reindex.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&reindex.stderr),
        String::from_utf8_lossy(&recorder_out.stderr)
    );
    let check = std::process::Command::new(&info)
        .arg(&bag)
        .arg("--check")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&check.stdout).into_owned();
    // The file is still damaged (check says so and exits 1): only the chunk open at the
    // kill, at most --flush-period (1 s) of messages, is lost.
    let problems = String::from_utf8_lossy(&check.stderr).into_owned();
    assert!(
        problems.contains("no end magic") && !check.status.success(),
        "{text}\n{problems}"
    );
    let decoded = decoded(&text);
    assert!(decoded > 50, "{text}");
    // Started before girona_sim, the recorder still records /clock with its real type
    // (not the builtin_interfaces/msg/Time every node's spinner subscribes it as).
    assert!(
        text.contains("rosgraph_msgs/msg/Clock") && !text.contains("builtin_interfaces/msg/Time"),
        "{text}"
    );
    table.push(format!(
        "bag_record SIGKILL: reindexed, {decoded} messages decode"
    ));
    eprintln!("{}", table.join("\n"));
    drop((sim, policy, sonar, reward));
    std::fs::remove_dir_all(&bag).unwrap();
    assert!(!Path::new(&bag).exists());
}

/// The decoded count of `bag_info --check`'s "Check: N decoded, ..." line.
fn decoded(text: &str) -> u64 {
    text.lines()
        .find_map(|l| l.trim().strip_prefix("Check:"))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}
