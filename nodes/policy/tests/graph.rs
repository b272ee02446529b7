//! policy_node in a graph (inside the private network namespace of
//! launch_scripts/test.sh), fed by this test: decisions equal the library runner's
//! for the same inputs and carry the observation's stamp; an episode event applies from
//! the observation of its stamp on, even when it arrives earlier; a stale input drives zero
//! thrust and control resumes when it returns; the model file is hot-reloaded while
//! the node runs, and a corrupt file keeps the running model; a beacon model decides
//! on the fix before its step, waiting for a receiver that tells its progress.

mod models;
mod steps;

use auv_msgs::auv::{EpisodeEvent, PolicyStep};
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_msgs::{Imu, LaserScan};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_policy::contract::{EncoderMeta, ObstacleEncoderMeta};
use auv_policy::encoder::BeaconHold;
use auv_policy::{Mode, Model, Observation, Runner, Sampler};
use auv_runtime::{RosNode, qos};
use auv_tests::harness::*;
use std::path::Path;
use std::time::{Duration, Instant};
use steps::{imu, motion, scan_of, stamp, twist};

/// Step k's sonar ranges; step 5 has a NaN (unusable: zero thrust for it).
fn ranges(k: u32) -> Vec<f32> {
    let mut r = steps::ranges(k);
    if k == 5 {
        r[2] = f32::NAN;
    }
    r
}

fn scan(k: u32) -> LaserScan {
    scan_of(k, ranges(k))
}

/// Replaces `to` atomically with the bytes of `from` (write beside, then rename).
/// The RESET of episode 0 at stamp 0, tracking waypoint 0.
fn reset_at_start() -> EpisodeEvent {
    EpisodeEvent {
        header: Header::new(stamp(0), ""),
        kind: EpisodeEvent::RESET,
        waypoint_index: 0,
        episode_id: 0,
    }
}

fn replace(from: &[u8], to: &Path) {
    let tmp = to.with_extension("onnx.partial");
    std::fs::write(&tmp, from).unwrap();
    std::fs::rename(&tmp, to).unwrap();
}

#[test]
fn decisions_watchdog_and_hot_reload() {
    require_private_netns();
    let domain = fresh_domain();
    let dir = std::env::temp_dir().join(format!("auv_policy_graph_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model_path = dir.join("model.onnx");
    std::fs::copy(models::path("obstacle_mlp.onnx"), &model_path).unwrap();
    let mut cmd = ros_command(env!("CARGO_BIN_EXE_policy_node"), domain);
    cmd.args(["--ros-args", "-p"])
        .arg(format!("model:={}", model_path.display()))
        .args(["-p", "input_timeout_s:=0.4", "-p", "reload_check_s:=0.2"]);
    let child = Guard::spawn("policy_node", &mut cmd);
    let mut node = test_node("policy_test", domain);
    let scans = node
        .publisher::<LaserScan>("sonar/scan", qos::reliable(10))
        .unwrap();
    let twists = node
        .publisher::<TwistStamped>("dvl/twist", qos::reliable(10))
        .unwrap();
    let imus = node
        .publisher::<Imu>("imu/data", qos::reliable(10))
        .unwrap();
    let events = node
        .publisher::<EpisodeEvent>("episode/events", qos::reliable(10))
        .unwrap();
    let setpoints = node
        .subscriber::<Float64MultiArray>("thrusters/setpoints", qos::reliable(100))
        .unwrap();
    let steps = node
        .subscriber::<PolicyStep>("policy/step", qos::reliable(100))
        .unwrap();
    assert!(
        wait_for(&node, Duration::from_secs(20), || {
            scans.subscription_count(&node) > 0 && steps.publisher_count(&node) > 0
        }),
        "policy_node did not match"
    );
    events.publish(reset_at_start()).unwrap();
    // Phase 1 (k 1..=10): all inputs. Phase 2 (11..=20): no twist (stale after 0.4 s).
    // Phase 3 (21..=30): all inputs again. Phase 4 (31..=45): the model file is first
    // corrupted, then replaced by v2.
    let mut received: Vec<(Setpoints, Instant)> = Vec::new();
    let mut recorded: Vec<PolicyStep> = Vec::new();
    let mut collect = |node: &RosNode| {
        wait_for(node, Duration::from_millis(100), || {
            while let Ok(Some(m)) = setpoints.try_recv() {
                received.push((Setpoints::from_msg(&m), Instant::now()));
            }
            while let Ok(Some(s)) = steps.try_recv() {
                recorded.push(s);
            }
            false
        });
    };
    for k in 1..=45u32 {
        if k == 25 {
            // Waypoint 0 reached in the state of step 26, sent before step 25's inputs:
            // step 25 still tracks waypoint 0, step 26 tracks waypoint 1.
            events
                .publish(EpisodeEvent {
                    header: Header::new(stamp(26), ""),
                    kind: EpisodeEvent::WAYPOINT_REACHED,
                    waypoint_index: 0,
                    episode_id: 0,
                })
                .unwrap();
        }
        if !(11..=20).contains(&k) {
            twists.publish(twist(k)).unwrap();
        }
        imus.publish(imu(k)).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        scans.publish(scan(k)).unwrap();
        if k == 31 {
            replace(b"this is not an onnx model", &model_path);
        }
        if k == 38 {
            replace(
                &std::fs::read(models::path("obstacle_mlp_v2.onnx")).unwrap(),
                &model_path,
            );
        }
        collect(&node);
    }
    let out = child.interrupt(Duration::from_secs(10));
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{}", describe("policy_node", &out));

    // The same decisions from the library, for the same inputs.
    let mut reference = Runner::new(
        Model::load(&models::path("obstacle_mlp.onnx")).unwrap(),
        Sampler::new(Mode::Deterministic, 0),
    );
    let by_stamp = |k: u32| -> Option<&Setpoints> {
        received
            .iter()
            .map(|r| &r.0)
            .find(|s| s.stamp == Some(stamp(k)))
    };
    let nan = by_stamp(5).unwrap_or_else(|| panic!("no setpoints for step 5\n{log}"));
    assert!(nan.values.iter().all(|v| *v == 0.0), "NaN scan: {nan:?}");
    assert!(log.contains("sonar range is NaN"), "{log}");
    for k in (1..=4).chain(6..=10).chain(21..=30) {
        if k == 26 {
            reference.waypoint_reached(0);
        }
        let r = ranges(k);
        let observation = Observation::Obstacle {
            stamp_ns: stamp(k).to_nanos() as u64,
            ranges: &r,
            motion: motion(k),
            beacon: None,
        };
        let want = reference.step(observation).unwrap();
        if k == 26 {
            // The code matters: still tracking waypoint 0, step 26 would differ.
            let mut before = Runner::new(
                Model::load(&models::path("obstacle_mlp.onnx")).unwrap(),
                Sampler::new(Mode::Deterministic, 0),
            );
            let old = before.step(observation).unwrap().decision.setpoints;
            let moved = old
                .iter()
                .zip(&want.decision.setpoints)
                .any(|(a, b)| (a - b).abs() > 1e-4);
            assert!(moved, "{old:?} vs {:?}", want.decision.setpoints);
        }
        let got = by_stamp(k).unwrap_or_else(|| panic!("no setpoints for step {k}\n{log}"));
        assert!(got.values.iter().any(|v| *v != 0.0), "step {k}: {got:?}");
        for (a, b) in got.values.iter().zip(want.decision.setpoints) {
            assert!(
                (a - b).abs() < 1e-6,
                "step {k}: {:?} vs {:?}",
                got.values,
                want.decision.setpoints
            );
        }
    }
    // Without the twist: zero thrust once the last twist (k = 10) is 0.4 s old.
    for k in 16..=20 {
        let got = by_stamp(k).unwrap_or_else(|| panic!("no setpoints for step {k}\n{log}"));
        assert!(
            got.values.iter().all(|v| *v == 0.0),
            "step {k} not zero: {got:?}"
        );
    }
    assert!(
        log.contains("zero thrust: /girona500/dvl/twist: last message"),
        "{log}"
    );
    assert!(log.contains("inputs usable again"), "{log}");
    // Hot reload: the corrupt file is refused and the old model keeps deciding, then
    // v2 takes over.
    assert!(
        log.contains("not an ONNX model") && log.contains("keeping model model.onnx@test-7"),
        "{log}"
    );
    assert!(
        log.contains("model model.onnx@test-8 now in control (was model.onnx@test-7)"),
        "{log}"
    );
    let ids: Vec<&str> = recorded.iter().map(|s| s.model_id.as_str()).collect();
    assert!(
        ids.contains(&"model.onnx@test-7") && ids.last() == Some(&"model.onnx@test-8"),
        "{ids:?}"
    );
    for k in 31..=36 {
        assert!(
            by_stamp(k).is_some_and(|s| s.values.iter().any(|v| *v != 0.0)),
            "step {k}"
        );
    }
    // policy/step carries the observation (5 ranges + 9 motion values, normalised).
    assert!(
        recorded
            .iter()
            .all(|s| s.observation.len() == 14 && s.action.len() == 3)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Step k's beacon fix: the pinger ahead and to port, closing in.
fn fix(k: u32) -> [f64; 2] {
    [30.0 - f64::from(k) * 0.1, 5.0]
}

/// policy_node running the shipped beacon model, fed by this test's publishers; the
/// episode has been reset at stamp 0.
struct BeaconRig {
    child: Guard,
    node: RosNode,
    scans: auv_runtime::Publisher<LaserScan>,
    twists: auv_runtime::Publisher<TwistStamped>,
    imus: auv_runtime::Publisher<Imu>,
    fixes: auv_runtime::Publisher<auv_msgs::geometry_msgs::PointStamped>,
    progress: auv_runtime::Publisher<Header>,
    setpoints: auv_runtime::Subscriber<Float64MultiArray>,
    received: Vec<Setpoints>,
}

impl BeaconRig {
    fn start(params: &[&str]) -> BeaconRig {
        require_private_netns();
        let domain = fresh_domain();
        let mut cmd = ros_command(env!("CARGO_BIN_EXE_policy_node"), domain);
        cmd.args(["--ros-args", "-p"])
            .arg(format!("model:={}", beacon_model().display()));
        for p in params {
            cmd.args(["-p", p]);
        }
        let child = Guard::spawn("policy_node", &mut cmd);
        let mut node = test_node("policy_beacon_test", domain);
        let reliable = qos::reliable(10);
        let mut rig = BeaconRig {
            child,
            scans: node.publisher("sonar/scan", reliable.clone()).unwrap(),
            twists: node.publisher("dvl/twist", reliable.clone()).unwrap(),
            imus: node.publisher("imu/data", reliable.clone()).unwrap(),
            fixes: node.publisher("beacon/relative", reliable.clone()).unwrap(),
            progress: node.publisher("beacon/progress", reliable.clone()).unwrap(),
            setpoints: node
                .subscriber("thrusters/setpoints", qos::reliable(100))
                .unwrap(),
            received: Vec::new(),
            node,
        };
        let events = rig
            .node
            .publisher::<EpisodeEvent>("episode/events", reliable)
            .unwrap();
        assert!(
            wait_for(&rig.node, Duration::from_secs(20), || {
                rig.fixes.subscription_count(&rig.node) > 0
                    && rig.progress.subscription_count(&rig.node) > 0
                    && events.subscription_count(&rig.node) > 0
                    && rig.setpoints.publisher_count(&rig.node) > 0
            }),
            "policy_node did not match"
        );
        events.publish(reset_at_start()).unwrap();
        rig
    }

    fn fix(&self, k: u32) {
        let [x, y] = fix(k);
        self.fixes
            .publish(auv_msgs::geometry_msgs::PointStamped {
                header: Header::new(stamp(k), "girona500/base_link"),
                point: auv_msgs::geometry_msgs::Point { x, y, z: 0.0 },
            })
            .unwrap();
    }

    /// Step k's twist and IMU, then its scan (clear ranges of 8 m).
    fn observe(&self, k: u32) {
        self.twists.publish(twist(k)).unwrap();
        self.imus.publish(imu(k)).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        let mut clean = scan(k);
        clean.ranges = vec![8.0; 5];
        self.scans.publish(clean).unwrap();
    }

    /// Takes the setpoints that come within `wait`.
    fn collect(&mut self, wait: Duration) {
        let (node, setpoints, received) = (&self.node, &self.setpoints, &mut self.received);
        wait_for(node, wait, || {
            while let Ok(Some(m)) = setpoints.try_recv() {
                received.push(Setpoints::from_msg(&m));
            }
            false
        });
    }

    /// Stops the node (which must exit cleanly) and returns its log.
    fn stop(self) -> (Vec<Setpoints>, String) {
        let out = self.child.interrupt(Duration::from_secs(10));
        assert!(out.status.success(), "{}", describe("policy_node", &out));
        (
            self.received,
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }
}

fn beacon_model() -> std::path::PathBuf {
    repo_root().join("nodes/policy/models/obstacle_beacon.onnx")
}

/// Asserts the setpoints of each step k in `compared` are the library runner's on
/// clear ranges, step k's motion and the newest fix stamped before it (`fixed(j)`:
/// whether the test published step j's fix), as training decides. The runner takes
/// every step from 1 to the last compared, as the node does (it steps the planner on
/// the steps it holds on too).
fn assert_decided_on_previous_fix(
    received: &[Setpoints],
    compared: &[u32],
    fixed: impl Fn(u32) -> bool,
    log: &str,
) {
    let loaded = Model::load(&beacon_model()).unwrap();
    // u v r, cos and sin of the heading, range, cos and sin of the bearing and the fix
    // flag, then cos and sin of the planner's heading error and its flag: no one-hot
    // code.
    assert_eq!(loaded.meta().motion_len(), 12);
    let EncoderMeta::Obstacle(ObstacleEncoderMeta {
        beacon: Some(beacon),
        ..
    }) = &loaded.meta().encoder
    else {
        panic!("not a beacon model");
    };
    let mut hold = BeaconHold::new(beacon);
    let mut reference = Runner::new(loaded, Sampler::new(Mode::Deterministic, 0));
    let last = compared.iter().copied().max().unwrap_or(0);
    for k in 1..=last {
        if k > 1 && fixed(k - 1) {
            hold.push(stamp(k - 1).to_nanos() as u64, fix(k - 1));
        }
        let want = reference
            .step(Observation::Obstacle {
                stamp_ns: stamp(k).to_nanos() as u64,
                ranges: &[8.0; 5],
                motion: motion(k),
                beacon: hold.at(stamp(k).to_nanos() as u64),
            })
            .unwrap();
        if !compared.contains(&k) {
            continue;
        }
        let got = received
            .iter()
            .find(|s| s.stamp == Some(stamp(k)))
            .unwrap_or_else(|| panic!("no setpoints for step {k}\n{log}"));
        for (a, b) in got.values.iter().zip(want.decision.setpoints) {
            assert!((a - b).abs() < 1e-6, "step {k}: {:?} vs {b}", got.values);
        }
    }
}

#[test]
fn a_beacon_model_decides_on_the_previous_fix_and_holds_without_fixes() {
    let mut rig = BeaconRig::start(&["beacon_timeout_s:=0.4"]);
    // Fixes for k 1..=10 and 26..=35; none for 11..=25 (older than 0.4 s from about 16).
    // No progress is published: a receiver that does not tell it is not waited for.
    let with_fix = |k: u32| !(11..=25).contains(&k);
    for k in 1..=35u32 {
        if with_fix(k) {
            rig.fix(k);
        }
        rig.observe(k);
        rig.collect(Duration::from_millis(100));
    }
    let (received, log) = rig.stop();
    let compared: Vec<u32> = (2..=10).chain(27..=35).collect();
    assert_decided_on_previous_fix(&received, &compared, with_fix, &log);
    // No fix for 0.4 s: zero thrust, said so, and control again once fixes return.
    for k in 17..=25 {
        let got = received
            .iter()
            .find(|s| s.stamp == Some(stamp(k)))
            .unwrap_or_else(|| panic!("no setpoints for step {k}\n{log}"));
        assert!(got.values.iter().all(|v| *v == 0.0), "step {k}: {got:?}");
    }
    assert!(
        log.contains("zero thrust: /girona500/beacon/relative: no fix for"),
        "{log}"
    );
    assert!(log.contains("inputs usable again"), "{log}");
}

#[test]
fn a_beacon_model_waits_for_the_receivers_progress() {
    // A receiver a whole step behind: step k - 1's fix (and step k's progress) come
    // 150 ms after step k's scan. Waiting on beacon/progress, every step still decides
    // on the fix of the step before, as in training; deciding at the scan would use
    // the fix of two steps before.
    let mut rig = BeaconRig::start(&["sync_wait_s:=2.0"]);
    rig.progress.publish(Header::new(stamp(0), "")).unwrap();
    for k in 1..=8u32 {
        rig.observe(k);
        std::thread::sleep(Duration::from_millis(150));
        if k > 1 {
            rig.fix(k - 1);
        }
        rig.progress
            .publish(Header::new(stamp(k), "girona500/base_link"))
            .unwrap();
        rig.collect(Duration::from_millis(100));
    }
    let (received, log) = rig.stop();
    let compared: Vec<u32> = (2..=8).collect();
    assert_decided_on_previous_fix(&received, &compared, |_| true, &log);
}
