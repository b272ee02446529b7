//! Our recorder in a mixed graph: an rclpy teleop (tests/python/sim_rclpy.py, the
//! Jazzy wheels in the test venv) drives girona_sim while bag_record records every
//! topic; the bag holds rclpy's setpoints as rclpy sent them beside our odometry,
//! and the vehicle moved under them.

use auv_bag::BagReader;
use auv_msgs::cdr;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_tests::harness::{
    Guard, describe, fresh_domain, json_summary, repo_root, require_private_netns, ros_command,
    spawn_node, venv_python, workspace_binary,
};
use auv_tests::tracks::odometry_track;
use std::ops::ControlFlow;
use std::time::Duration;

#[test]
fn bag_record_records_an_rclpy_teleop_driving_girona_sim() {
    require_private_netns();
    let domain = fresh_domain();
    let world = repo_root().join("scenarios/open_water.yaml");
    let bag = std::env::temp_dir().join(format!("auv_mixed_graph_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    let recorder = Guard::spawn(
        "bag_record",
        ros_command(workspace_binary("bag_record"), domain)
            .args(["-a", "-o"])
            .arg(&bag)
            .args(["--stats-period", "0"]),
    );
    let sim = spawn_node(
        "girona_sim",
        domain,
        &[format!("scenario:={}", world.display())],
    );
    std::thread::sleep(Duration::from_millis(500));
    let mut py = ros_command(venv_python(), domain);
    py.arg(repo_root().join("tests/python/sim_rclpy.py"))
        .args(["drive", "5", "0.8,0.8,0,0,0"]);
    let out = Guard::spawn("rclpy sim_rclpy drive", &mut py).wait(Duration::from_secs(60));
    let summary = json_summary("rclpy", &out);
    let sim_out = sim.interrupt(Duration::from_secs(10));
    let recorded = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded.status.success(),
        "{}",
        describe("bag_record", &recorded)
    );
    eprintln!("rclpy saw: {summary}");
    // rclpy's setpoints, decoded from the bag: the values it published, every one.
    let mut setpoints = Vec::new();
    BagReader::open(&bag)
        .unwrap()
        .read(|m| {
            if m.topic() == "/girona500/thrusters/setpoints" {
                setpoints.push(cdr::decode::<Float64MultiArray>(m.data).unwrap().data);
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    // 10 Hz for 5 s of wall time, the first few sent before discovery matched.
    assert!(
        setpoints.len() >= 40,
        "{} setpoints recorded",
        setpoints.len()
    );
    assert!(
        setpoints.iter().all(|s| s == &[0.8, 0.8, 0.0, 0.0, 0.0]),
        "{setpoints:?}"
    );
    // Our odometry beside them: the vehicle surged east under rclpy's command (until
    // rclpy's ~/reset call put it back at the start).
    let track = odometry_track(&bag);
    let east = track.values().map(|p| p.0).fold(f64::MIN, f64::max);
    assert!(
        east > 1.5 && track.len() >= 40,
        "{} poses, {east} m east at most: {}",
        track.len(),
        describe("girona_sim", &sim_out)
    );
    let _ = std::fs::remove_dir_all(&bag);
}
