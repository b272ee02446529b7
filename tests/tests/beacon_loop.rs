//! The beacon variant over DDS: girona_sim (lockstep) in a generated maze it never
//! trained in, sonar_publisher, beacon_publisher and policy_node with the shipped
//! obstacle_beacon.onnx as separate processes in the private network namespace. One
//! held-out episode: every waypoint, no collision, on the in-process evaluation's
//! track of the same seed.

use auv_tests::harness::repo_root;
use auv_tests::tracks::{assert_on_track, lockstep_episode};
use std::time::Duration;

/// How far the graph's track may stray from the in-process one of the same seed, m.
/// A step uses the newest fix stamped before it, and policy_node waits (up to its
/// sync_wait_s) until beacon_publisher's progress reaches the step's stamp, so a
/// beacon_publisher that falls behind (a loaded machine: a lockstep cycle takes about
/// 3.5 ms) delays the step instead of changing it. Before that wait the track left the
/// trainer's in 2 of 2 runs with one core spinning, and once in CI. Two other races
/// that did change the track are closed: beacon_publisher switches pingers on the pose
/// that reaches a waypoint (not on the event, which may come after that pose), and
/// policy_node's first steps decide without a fix instead of holding zero thrust until
/// one comes. The tolerance only allows for a different floating-point summation order.
const TRACK_TOLERANCE_M: f64 = 1e-9;

#[test]
fn the_beacon_policy_flies_a_maze_it_never_saw_over_dds() {
    let root = repo_root();
    let scenario = root.join("scenarios/maze_generated.yaml");
    let model = root.join("nodes/policy/models/obstacle_beacon.onnx");
    // A maze training never drew (training seeds stay below 2^40): the fourth of the
    // held-out evaluation's, one it finishes (it succeeds in 92 of 100).
    let seed = 1099511627779;
    let run = lockstep_episode(
        &scenario,
        seed,
        &["sonar_publisher", "beacon_publisher"],
        &model,
        Duration::from_secs(300),
    );
    assert_eq!(run.count("WaypointReached"), 3, "{}", run.log);
    assert_eq!(run.count("Done"), 1, "{}", run.log);
    assert_eq!(run.count("Collision"), 0, "{}", run.log);
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
    let track =
        auv_train::eval::obstacle_track(&model, &scenario, &Default::default(), seed).unwrap();
    assert_on_track(&run.track, &track, TRACK_TOLERANCE_M);
}
