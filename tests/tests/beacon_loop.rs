//! The beacon variant over DDS: girona_sim (lockstep) in a generated maze it never
//! trained in, sonar_publisher, beacon_publisher and policy_node with the shipped
//! obstacle_beacon.onnx as separate processes in the private network namespace. One
//! held-out episode: every waypoint, no collision, on the in-process evaluation's
//! track of the same seed.

use auv_tests::harness::{
    describe, fresh_domain, record_odometry, repo_root, require_private_netns, spawn_node,
};
use auv_tests::tracks::{odometry_track, track_errors};
use std::time::Duration;

/// How far the graph's track may stray from the in-process one of the same seed, m.
/// A step uses the newest fix stamped before it; in lockstep that fix was published a
/// whole control cycle earlier, so the graph sees the trainer's fixes unless
/// beacon_publisher falls more than a cycle behind. Two races that did change the
/// track are closed: beacon_publisher switches pingers on the pose that reaches a
/// waypoint (not on the event, which may come after that pose), and policy_node's
/// first steps decide without a fix instead of holding zero thrust until one comes.
/// Measured: identical to the last bit (3 of 3 runs, 1 128 steps); the tolerance only
/// allows for a different floating-point summation order.
const TRACK_TOLERANCE_M: f64 = 1e-9;

#[test]
fn the_beacon_policy_flies_a_maze_it_never_saw_over_dds() {
    require_private_netns();
    let domain = fresh_domain();
    let root = repo_root();
    let scenario = root.join("scenarios/maze_generated.yaml");
    let model = root.join("nodes/policy/models/obstacle_beacon.onnx");
    // A maze training never drew (training seeds stay below 2^40): the fourth of the
    // held-out evaluation's, the first it finishes (it succeeds in 59 of 100).
    let seed = "1099511627779";
    let node = |name: &str, params: &[String]| spawn_node(name, domain, params);
    let world = [
        format!("scenario:={}", scenario.display()),
        format!("seed:={seed}"),
    ];
    let _sonar = node("sonar_publisher", &world);
    let _beacon = node("beacon_publisher", &world);
    let _policy = node(
        "policy_node",
        &[
            format!("model:={}", model.display()),
            "sync_wait_s:=2.0".into(),
        ],
    );
    let bag = std::env::temp_dir().join(format!("auv_beacon_loop_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    let recorder = record_odometry(domain, &bag);
    std::thread::sleep(Duration::from_millis(500));
    let mut sim_params = world.to_vec();
    sim_params.extend(["mode:=lockstep".into(), "max_episodes:=1".into()]);
    let sim = node("girona_sim", &sim_params);
    let out = sim.wait(Duration::from_secs(300));
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{}", describe("girona_sim", &out));
    let count = |what: &str| log.matches(&format!(": {what} (")).count();
    assert_eq!(count("WaypointReached"), 3, "{log}");
    assert_eq!(count("Done"), 1, "{log}");
    assert_eq!(count("Collision"), 0, "{log}");
    let recorded = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded.status.success(),
        "{}",
        describe("bag_record", &recorded)
    );
    let graph = odometry_track(&bag);
    let scenario = auv_sim::Scenario::load(&scenario).unwrap();
    let seed: u64 = seed.parse().unwrap();
    let track =
        auv_train::eval::obstacle_track(&model, &scenario, &Default::default(), seed).unwrap();
    let (mean, worst, at) = track_errors(&graph, &track);
    eprintln!(
        "graph vs in-process over {} steps: mean {mean:.3e} m, worst {worst:.3e} m at {at:.1} s",
        track.len()
    );
    assert!(
        worst <= TRACK_TOLERANCE_M,
        "the graph strayed {worst:.3e} m from the in-process track at {at:.1} s (tolerance {TRACK_TOLERANCE_M} m)"
    );
    let _ = std::fs::remove_dir_all(&bag);
}
