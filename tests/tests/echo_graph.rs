//! What a ROS user sees of our graphs: rclpy, with auv_msgs and cola2_msgs built by
//! colcon into the test venv (launch_scripts/build_overlay.sh), subscribes to every
//! topic the obstacle and pipeline graphs publish (tests/python/echo_graph.py), our own
//! types included, and decodes each message to the values the Rust side sent: those
//! bag_record recorded from the same publishers, decoded by auv_msgs.

use auv_tests::echo;
use auv_tests::harness::*;
use std::collections::BTreeMap;
use std::time::Duration;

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
    let rclpy = echo::start(domain, seconds + 4, &json, &[]);
    std::thread::sleep(Duration::from_secs(2));
    let running: Vec<_> = nodes
        .iter()
        .map(|(n, p)| spawn_node(n, domain, p))
        .collect();
    // The start's RESET went out before its subscribers matched: a second episode
    // starts once everyone has, so episode/events has a message for both sides.
    std::thread::sleep(Duration::from_secs(seconds / 2));
    reset_episode(domain);
    let theirs = echo::finish(rclpy, &json, false, Duration::from_secs(seconds + 60));
    for guard in running.into_iter().rev() {
        guard.interrupt(Duration::from_secs(10));
    }
    let recorded_out = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded_out.status.success(),
        "{}",
        describe("bag_record", &recorded_out)
    );
    let seen = echo::assert_decoded_as_recorded(&echo::recorded(&bag), &theirs);
    let _ = std::fs::remove_dir_all(&dir);
    seen
}

/// Calls girona_sim's ~/reset.
fn reset_episode(domain: u16) {
    call_trigger(domain, "/girona500/girona_sim/reset");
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
