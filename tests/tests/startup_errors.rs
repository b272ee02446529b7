//! A node started with bad arguments, parameters or environment exits non-zero at
//! once with a message naming the problem; none of these reach DDS.

use std::process::Command;

const PROBE: &str = env!("CARGO_BIN_EXE_interop_probe");

fn fails_with(args: &[&str], env: &[(&str, &str)], needle: &str) {
    let out = Command::new(PROBE)
        .args(args)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} started anyway");
    assert!(
        stderr.contains(needle),
        "{args:?}: expected {needle:?} in:\n{stderr}"
    );
}

#[test]
fn bad_parameters_are_named_at_startup() {
    fails_with(
        &["serve", "--ros-args", "-p", "rate_hz:=fast"],
        &[],
        "parameter `rate_hz`",
    );
    fails_with(
        &["serve", "--ros-args", "-p", "rate_hz:=0"],
        &[],
        "outside [0.1, 1000]",
    );
    fails_with(
        &["serve", "--ros-args", "-p", "rat_hz:=3"],
        &[],
        "unknown parameter `rat_hz`",
    );
    fails_with(
        &["serve", "--ros-args", "--params-file", "/nonexistent.yaml"],
        &[],
        "/nonexistent.yaml",
    );
}

#[test]
fn bad_arguments_and_environment_are_named() {
    fails_with(
        &["serve", "--ros-args", "--frobnicate"],
        &[],
        "unknown ROS argument `--frobnicate`",
    );
    fails_with(
        &["serve", "--ros-args", "-r", "__ns:=/bad-ns"],
        &[],
        "not a valid ROS namespace",
    );
    fails_with(&["serve"], &[("ROS_DOMAIN_ID", "999")], "ROS_DOMAIN_ID");
}

/// Every node answers `--help` (before any DDS participant exists, so outside the
/// private namespace too) with its usage and every parameter it declares.
#[test]
fn every_node_lists_its_parameters_on_help() {
    let nodes: [(&str, &[&str]); 5] = [
        (
            "girona_sim",
            &["scenario", "setpoint_timeout_s", "max_episodes"],
        ),
        ("sonar_publisher", &["scenario", "seed", "robot_name"]),
        ("camera_publisher", &["scenario", "seed", "robot_name"]),
        ("reward_node", &["mode", "obstacle.arrival_bonus"]),
        ("policy_node", &["model", "input_timeout_s", "sync_wait_s"]),
    ];
    for (node, params) in nodes {
        let out = Command::new(auv_tests::harness::workspace_binary(node))
            .arg("--help")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{node} --help failed: {stdout}");
        assert!(
            stdout.contains("usage:") && stdout.contains("parameters:"),
            "{stdout}"
        );
        for p in params {
            assert!(
                stdout
                    .lines()
                    .any(|l| l.trim_start().starts_with(&format!("{p} "))),
                "{node} --help does not list {p}:\n{stdout}"
            );
        }
    }
}
