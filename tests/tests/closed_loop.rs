//! The closed loop over DDS with the shipped obstacle policy: girona_sim (lockstep),
//! sonar_publisher and policy_node as separate processes in the private network
//! namespace, one held-out episode of the default maze: every waypoint, no collision,
//! and the same trajectory as the trainer's in-process evaluation of the same seed;
//! and the same episode through COLA2's interface (NavSts in, cola2 Setpoints out),
//! with rclpy watching both COLA2 topics; and through COLA2's body-velocity requests
//! (controller/body_velocity_req, flown by girona_sim's velocity controller).

use auv_tests::harness::repo_root;
use auv_tests::tracks::{GraphEpisode, Interface, assert_on_track, lockstep_episode_on};
use std::path::PathBuf;
use std::time::Duration;

/// How far the graph's track may stray from the in-process one of the same seed, m.
/// Both run the same simulator, sonar model and noise streams, encoder and ONNX file,
/// and lockstep makes the graph's timing irrelevant, so the tracks are the same to
/// the last bit (measured: 0 m over all 1248 steps); the tolerance only allows for a
/// different floating-point summation order should one appear.
const TRACK_TOLERANCE_M: f64 = 1e-9;

/// One held-out episode of the default maze with the shipped obstacle policy on
/// `interface`: every waypoint, no collision. The run, the scenario and the model.
fn fly_the_default_maze(interface: Interface, seed: u64) -> (GraphEpisode, PathBuf, PathBuf) {
    let root = repo_root();
    let scenario = root.join("scenarios/maze_simple.yaml");
    let model = root.join("nodes/policy/models/obstacle.onnx");
    let run = lockstep_episode_on(
        interface,
        &scenario,
        seed,
        &["sonar_publisher"],
        &model,
        Duration::from_secs(240),
    );
    let log = &run.log;
    assert_eq!(run.count("WaypointReached"), 3, "{log}");
    assert_eq!(run.count("Done"), 1, "{log}");
    assert_eq!(run.count("Collision"), 0, "{log}");
    (run, scenario, model)
}

#[test]
fn the_shipped_obstacle_policy_flies_the_default_maze_over_dds() {
    // A seed training never used (training seeds stay below 2^40).
    let seed = 1099511627776;
    let (run, scenario, model) = fly_the_default_maze(Interface::Native, seed);
    let log = &run.log;
    // The same seed in-process (auv_train's evaluation: the same simulator, sonar
    // noise, encoder and ONNX file) reports its episode time within one control
    // period (0.1 s) of the graph's DONE stamp.
    let done_s: f64 = log
        .lines()
        .find(|l| l.contains(": Done ("))
        .and_then(|l| l.split(" at ").nth(1))
        .and_then(|t| t.split(" s:").next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no Done time in {log}"));
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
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
    // Position by position, stamp by stamp.
    let track =
        auv_train::eval::obstacle_track(&model, &scenario, &Default::default(), seed).unwrap();
    assert_on_track(&run.track, &track, TRACK_TOLERANCE_M);
}

/// How far the COLA2 interface's track may stray from the native one, m. NavSts
/// carries orientation and rates as float32 (the native IMU and twist are float64), so
/// the observations differ in their last bits and the closed loop amplifies that
/// (measured on this seed: mean 3.4 cm, worst 8.8 cm over 123 s); a DVL velocity the
/// navigator holds through a dropout also reaches the policy as a fresh one.
const COLA2_TOLERANCE_M: f64 = 0.15;

/// One held-out episode on a COLA2 `interface` whose command topic is `command`: rclpy,
/// with the rosidl-built cola2_msgs, decoded every state's NavSts and a command for
/// each (the loop waited for it before the start), and the track stays within
/// `tolerance_m` of the trainer's in-process one.
fn fly_cola2(interface: Interface, seed: u64, command: &str, tolerance_m: f64) {
    let (run, scenario, model) = fly_the_default_maze(interface, seed);
    let log = &run.log;
    assert!(log.contains("navigator/navigation"), "{log}");
    assert!(log.contains(command), "{log}");
    for topic in ["navigator/navigation", command] {
        let topic = format!("/girona500/{topic}");
        let got = run.rclpy.get(&topic).copied().unwrap_or_default();
        assert!(
            got >= run.track.len(),
            "rclpy decoded {got} messages on {topic} over {} states",
            run.track.len()
        );
    }
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
    let track =
        auv_train::eval::obstacle_track(&model, &scenario, &Default::default(), seed).unwrap();
    assert_on_track(&run.track, &track, tolerance_m);
}

#[test]
fn the_shipped_obstacle_policy_flies_the_same_track_through_cola2s_interface() {
    let command = "controller/thruster_setpoints";
    fly_cola2(Interface::Cola2, 1099511627777, command, COLA2_TOLERANCE_M);
}

/// How far the body-velocity route's track may stray from the native one, m. It is
/// another vehicle to the policy (girona_sim's velocity controller between its
/// decisions and the thrusters, asking at once for the velocity its thrust would
/// reach), so the track is near, not the same: measured on this seed, mean 0.31 m,
/// worst 0.54 m over 122 s, every waypoint and no collision.
const VELOCITY_TOLERANCE_M: f64 = 1.0;

#[test]
fn the_shipped_obstacle_policy_flies_the_maze_through_body_velocity_requests() {
    let command = "controller/body_velocity_req";
    fly_cola2(
        Interface::Cola2Velocity,
        1099511627778,
        command,
        VELOCITY_TOLERANCE_M,
    );
}
