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
