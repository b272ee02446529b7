//! The closed loop over DDS with the shipped obstacle policy: girona_sim (lockstep),
//! sonar_publisher and policy_node as separate processes in the private network
//! namespace, one held-out episode of the default maze: every waypoint, no collision,
//! and the same episode as the trainer's in-process evaluation of the same seed.

use auv_tests::harness::{
    Guard, describe, fresh_domain, repo_root, require_private_netns, ros_command, workspace_binary,
};
use std::time::Duration;

#[test]
fn the_shipped_obstacle_policy_flies_the_default_maze_over_dds() {
    require_private_netns();
    let domain = fresh_domain();
    let root = repo_root();
    let scenario = root.join("scenarios/maze_simple.yaml");
    let model = root.join("nodes/policy/models/obstacle.onnx");
    // A seed training never used (training seeds stay below 2^40).
    let seed = "1099511627776";
    let node = |name: &str, params: &[String]| {
        let mut cmd = ros_command(workspace_binary(name), domain);
        cmd.arg("--ros-args");
        for p in params {
            cmd.args(["-p", p]);
        }
        Guard::spawn(name, &mut cmd)
    };
    let _sonar = node(
        "sonar_publisher",
        &[
            format!("scenario:={}", scenario.display()),
            format!("seed:={seed}"),
        ],
    );
    let _policy = node(
        "policy_node",
        &[
            format!("model:={}", model.display()),
            "sync_wait_s:=2.0".into(),
        ],
    );
    std::thread::sleep(Duration::from_millis(500));
    let sim = node(
        "girona_sim",
        &[
            format!("scenario:={}", scenario.display()),
            format!("seed:={seed}"),
            "mode:=lockstep".into(),
            "max_episodes:=1".into(),
        ],
    );
    let out = sim.wait(Duration::from_secs(240));
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{}", describe("girona_sim", &out));
    let count = |what: &str| log.matches(&format!(": {what} (")).count();
    assert_eq!(count("WaypointReached"), 3, "{log}");
    assert_eq!(count("Done"), 1, "{log}");
    assert_eq!(count("Collision"), 0, "{log}");
    // The same seed in-process (auv_train's evaluation: the same simulator, sonar
    // noise, encoder and ONNX file) finishes within one control period (0.1 s) of the
    // graph: the graph's only difference is policy_node holding zero thrust until its
    // first twist and imu arrive.
    let done_s: f64 = log
        .lines()
        .find(|l| l.contains(": Done ("))
        .and_then(|l| l.split(" at ").nth(1))
        .and_then(|t| t.split(" s:").next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no Done time in {log}"));
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
    let seed: u64 = seed.parse().unwrap();
    let report =
        auv_train::eval::evaluate_obstacle(&model, &scenario, &Default::default(), 1, seed)
            .unwrap();
    let in_process = &report.per_episode[0];
    assert_eq!(in_process.ending, "done");
    assert!(
        (in_process.time_s - done_s).abs() <= 0.1 + 1e-9,
        "done at {done_s} s over DDS, {} s in-process",
        in_process.time_s
    );
}
