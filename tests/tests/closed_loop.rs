//! The closed loop over DDS with the shipped obstacle policy: girona_sim (lockstep),
//! sonar_publisher and policy_node as separate processes in the private network
//! namespace, one held-out episode of the default maze: every waypoint, no collision.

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
    let _policy = node("policy_node", &[format!("model:={}", model.display())]);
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
}
