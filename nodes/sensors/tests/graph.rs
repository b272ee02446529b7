//! The sensor nodes in a graph with girona_sim (inside the private network namespace
//! of launch_scripts/test.sh), received by rclpy: shapes, ranges, frames, and the
//! stamp of the ground-truth pose each message was computed from.

use auv_tests::harness::*;
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

fn node(binary: &str, domain: u16, scenario: &Path) -> std::process::Command {
    let program = match binary {
        "girona_sim" => workspace_binary(binary),
        "sonar_publisher" => env!("CARGO_BIN_EXE_sonar_publisher").into(),
        _ => env!("CARGO_BIN_EXE_camera_publisher").into(),
    };
    let mut cmd = ros_command(program, domain);
    cmd.args(["--ros-args", "-p"])
        .arg(format!("scenario:={}", scenario.display()));
    cmd
}

/// Runs girona_sim and `sensor` on `scenario` while rclpy listens for `seconds`.
fn rclpy_sees(sensor: &str, scenario: &str, seconds: u32) -> Value {
    require_private_netns();
    let domain = fresh_domain();
    let scenario = repo_root().join("scenarios").join(scenario);
    let sensor_node = Guard::spawn(sensor, &mut node(sensor, domain, &scenario));
    let sim = Guard::spawn("girona_sim", &mut node("girona_sim", domain, &scenario));
    let mut py = ros_command(venv_python(), domain);
    py.arg(repo_root().join("tests/python/sim_rclpy.py"))
        .args(["sensors", &seconds.to_string()]);
    let out = Guard::spawn("rclpy sensors", &mut py).wait(Duration::from_secs(60));
    let sim_out = sim.interrupt(Duration::from_secs(10));
    let sensor_out = sensor_node.interrupt(Duration::from_secs(10));
    assert!(
        sensor_out.status.success(),
        "{}\n{}",
        describe(sensor, &sensor_out),
        describe("girona_sim", &sim_out)
    );
    let v = json_summary("rclpy", &out);
    eprintln!("{sensor}: rclpy saw {v}");
    v
}

#[test]
fn rclpy_receives_sonar_scans_stamped_with_their_poses() {
    let v = rclpy_sees("sonar_publisher", "maze_simple.yaml", 4);
    let scan = &v["scan"];
    let n = scan["n"].as_u64().unwrap();
    assert!(n >= 30, "{n} scans in 4 s at 10 Hz");
    assert_eq!(scan["bad"].as_array().unwrap().len(), 0, "{scan}");
    // Every scan used a pose girona_sim published (allowing the last one in flight).
    assert!(scan["stamps_ok"].as_u64().unwrap() + 2 >= n, "{scan}");
    // At maze_simple's start the nearest things in view are the wall 5 m to starboard
    // (the -60 deg beam meets it at about 5.8 m) and a rock 8 m ahead.
    let nearest = scan["min_range"].as_f64().unwrap();
    assert!(nearest > 5.0 && nearest < 9.0, "{nearest}");
}

#[test]
fn rclpy_receives_camera_frames_stamped_with_their_poses() {
    let v = rclpy_sees("camera_publisher", "pipeline_straight.yaml", 4);
    let image = &v["image"];
    let n = image["n"].as_u64().unwrap();
    assert!(n >= 30, "{n} frames in 4 s at 10 Hz");
    assert_eq!(image["bad"].as_array().unwrap().len(), 0, "{image}");
    assert_eq!(image["size"], serde_json::json!([320, 240]));
    assert!(image["stamps_ok"].as_u64().unwrap() + 2 >= n, "{image}");
    let mean = image["mean"].as_f64().unwrap();
    assert!(
        mean > 10.0 && mean < 245.0,
        "a real picture, not black or white: {mean}"
    );
    let info = &v["info"];
    assert!(info["n"].as_u64().unwrap() >= 30 && info["bad"].as_array().unwrap().is_empty());
}
