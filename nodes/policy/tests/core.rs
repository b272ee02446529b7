//! Every rule of policy_node, on its core with time injected and no process started
//! (docs/architecture.md's policy table): events stamped before, at and after an
//! observation; the twist and IMU of the observation's stamp waited for, then older
//! ones used at the deadline; a stale input and a silent beacon hold zero thrust and
//! say why, and control resumes when they return; an overtaken observation is
//! skipped; the watchdog repeats zero thrust while observations stop; a reload
//! mid-episode keeps the episode, one for another task is refused; and the core fed
//! a recorded lockstep run (bags/obstacle_stochastic) makes the decisions the DDS
//! graph recorded, on the same observations.

use auv_bag::BagReader;
use auv_msgs::auv::{EpisodeEvent, PolicyStep};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::cola2_msgs::NavSts;
use auv_msgs::geometry_msgs::{Point, PointStamped, TwistStamped};
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::{Imu, LaserScan};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_policy::core::{Input, Output, PolicyCore, Settings, Topics};
use auv_policy::navigation::motion_of_messages;
use auv_policy::safety::SafetySettings;
use auv_policy::{Mode, Model, Motion, Observation, Runner, Sampler, Task};
use auv_timing::dvl::DvlHold;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use steps::{imu, motion, ranges, scan_of, stamp, twist};

mod steps;

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
}

fn runner(name: &str) -> Runner {
    Runner::new(
        Model::load(&shipped(name)).unwrap(),
        Sampler::new(Mode::Deterministic, 0),
    )
}

fn settings() -> Settings {
    Settings {
        input_timeout: Duration::from_millis(500),
        beacon_timeout: Duration::from_secs(2),
        sync_wait: Duration::from_millis(50),
        period: Duration::from_millis(100),
        frame: "girona500/base_link".to_owned(),
        safety: SafetySettings::default(),
    }
}

fn core(name: &str, t0: Instant) -> PolicyCore {
    PolicyCore::new(
        runner(name),
        settings(),
        Topics::relative(Task::Obstacle),
        t0,
    )
}

fn scan(k: u32) -> SensorFrame {
    SensorFrame::Scan(scan_of(k, ranges(k)))
}

fn event(at: Time, kind: u8, waypoint: u32) -> EpisodeEvent {
    EpisodeEvent {
        header: Header::new(at, ""),
        kind,
        waypoint_index: waypoint,
        episode_id: 0,
    }
}

fn ms(t0: Instant, ms: u64) -> Instant {
    t0 + Duration::from_millis(ms)
}

/// The setpoints among `out`, with their stamps.
fn setpoints(out: &[Output]) -> Vec<(Option<Time>, Vec<f64>)> {
    out.iter()
        .filter_map(|o| match o {
            Output::Setpoints(s) => Some((s.stamp, s.values.clone())),
            _ => None,
        })
        .collect()
}

fn logs(out: &[Output]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Output::Log(_, line) => Some(line.clone()),
            _ => None,
        })
        .collect()
}

/// Feeds step k's twist, IMU and scan at `now` and polls.
fn step(core: &mut PolicyCore, k: u32, now: Instant) -> Vec<Output> {
    core.on_twist(twist(k), now);
    core.on_imu(imu(k), now);
    core.on_observation(scan(k), now);
    core.poll(now)
}

/// The setpoints `reference` decides for step k.
fn want(reference: &mut Runner, k: u32) -> Vec<f64> {
    let r = ranges(k);
    reference
        .step(Observation::Obstacle {
            stamp_ns: stamp(k).to_nanos() as u64,
            ranges: &r,
            motion: motion(k),
            beacon: None,
        })
        .unwrap()
        .decision
        .setpoints
        .to_vec()
}

/// What the node says when control resumes.
fn resumed(c: &PolicyCore) -> String {
    format!(
        "inputs usable again: policy {} in control",
        c.runner().model().id()
    )
}

fn is_zero(values: &[f64]) -> bool {
    values.iter().all(|v| *v == 0.0)
}

#[test]
fn the_node_holds_zero_thrust_until_its_first_decision() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    let out = c.poll(t0);
    assert_eq!(setpoints(&out), vec![(None, vec![0.0; 5])]);
    assert_eq!(
        logs(&out),
        ["zero thrust: waiting for the first observation"]
    );
}

#[test]
fn an_event_applies_from_the_observation_of_its_stamp_on() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    let mut reference = runner("obstacle.onnx");
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    // Waypoint 0 reached at step 3's state, received before step 2's inputs: stamped
    // after step 2's observation, so step 2 still tracks waypoint 0.
    c.on_event(event(stamp(3), EpisodeEvent::WAYPOINT_REACHED, 0));
    // Waypoint 1 reached between steps 4 and 5: due at step 5.
    c.on_event(event(
        Time::from_nanos(stamp(5).to_nanos() - 1),
        EpisodeEvent::WAYPOINT_REACHED,
        1,
    ));
    for k in 1..=6 {
        if k == 3 || k == 5 {
            reference.waypoint_reached(k as usize / 2 - 1);
        }
        let out = step(&mut c, k, ms(t0, 100 * u64::from(k)));
        let got = setpoints(&out);
        assert_eq!(got.len(), 1, "step {k}: {out:?}");
        assert_eq!(got[0].0, Some(stamp(k)));
        assert_eq!(got[0].1, want(&mut reference, k), "step {k}");
        assert_eq!(c.runner().waypoint(), reference.waypoint(), "step {k}");
    }
    // The target matters: a runner still on waypoint 0 decides step 6 otherwise.
    let mut stuck = runner("obstacle.onnx");
    assert_ne!(want(&mut stuck, 6), want(&mut reference, 6));
}

#[test]
fn a_reset_starts_the_episode_again_and_drops_the_events_before_it() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    c.on_event(event(stamp(2), EpisodeEvent::WAYPOINT_REACHED, 0));
    step(&mut c, 2, ms(t0, 100));
    assert_eq!(c.runner().waypoint(), 1);
    // A simulator restarted: its RESET is stamped before the last observation; an
    // event of the old run still pending (stamped 9) is moot.
    c.on_event(event(stamp(9), EpisodeEvent::WAYPOINT_REACHED, 1));
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    let out = step(&mut c, 1, ms(t0, 1300));
    assert_eq!(setpoints(&out).len(), 1, "{out:?}");
    assert_eq!(c.runner().waypoint(), 0);
    step(&mut c, 10, ms(t0, 1400));
    assert_eq!(
        c.runner().waypoint(),
        0,
        "the old run's event never applies"
    );
}

#[test]
fn a_decision_waits_for_the_inputs_of_its_stamp_then_takes_older_ones() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    let mut reference = runner("obstacle.onnx");
    // Step 1: the scan comes first; the decision waits for the twist, then the IMU.
    c.on_twist(twist(0), t0);
    c.on_imu(imu(0), t0);
    c.on_observation(scan(1), ms(t0, 100));
    assert_eq!(c.awaited(), Some(Input::Twist));
    assert_eq!(c.next_deadline(), ms(t0, 150), "sync_wait after the scan");
    assert!(c.poll(ms(t0, 110)).is_empty());
    c.on_twist(twist(1), ms(t0, 115));
    assert_eq!(c.awaited(), Some(Input::Imu));
    assert!(c.poll(ms(t0, 115)).is_empty());
    c.on_imu(imu(1), ms(t0, 120));
    assert_eq!(c.awaited(), None);
    let out = c.poll(ms(t0, 120));
    assert_eq!(
        setpoints(&out),
        vec![(Some(stamp(1)), want(&mut reference, 1))]
    );
    assert_eq!(
        logs(&out),
        [resumed(&c)],
        "the first decision ends the initial hold"
    );
    // Step 2: no IMU of its stamp by the deadline: the older one, with a warning.
    c.on_twist(twist(2), ms(t0, 200));
    c.on_observation(scan(2), ms(t0, 200));
    assert!(c.poll(ms(t0, 249)).is_empty());
    let out = c.poll(ms(t0, 250));
    let expected = {
        let r = ranges(2);
        let m = motion_of_messages(&mut DvlHold::default(), &twist(2), &imu(1)).unwrap();
        reference
            .step(Observation::Obstacle {
                stamp_ns: stamp(2).to_nanos() as u64,
                ranges: &r,
                motion: m,
                beacon: None,
            })
            .unwrap()
            .decision
            .setpoints
            .to_vec()
    };
    assert_eq!(setpoints(&out), vec![(Some(stamp(2)), expected)]);
    assert_eq!(
        logs(&out),
        [
            "no twist and IMU stamped 0.200 s within 0.050 s: deciding with those of 0.100 s \
          (raise sync_wait_s for lockstep runs)"
        ]
    );
}

/// A node far behind its twist and IMU (a lockstep run's bag played at its recorded
/// pace on a loaded machine) still decides each scan with those of its stamp; past
/// the history it holds, it says so.
#[test]
fn a_node_far_behind_its_twist_and_imu_still_decides_with_those_of_its_stamp() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    let mut reference = runner("obstacle.onnx");
    for k in 1..=1000 {
        c.on_twist(twist(k), t0);
        c.on_imu(imu(k), t0);
    }
    c.on_observation(scan(1), t0);
    let out = c.poll(t0);
    assert_eq!(
        setpoints(&out),
        vec![(Some(stamp(1)), want(&mut reference, 1))]
    );
    assert_eq!(logs(&out), [resumed(&c)]);
    for k in 1001..=2100 {
        c.on_twist(twist(k), t0);
        c.on_imu(imu(k), t0);
    }
    c.on_observation(scan(2), t0);
    let logs = logs(&c.poll(t0));
    assert_eq!(
        logs,
        [
            "dvl/twist and imu/data hold nothing stamped at or before 0.200 s (this node fell \
          more than 1024 messages behind them, or joined after): deciding with those up to \
          107.700 s"
        ]
    );
}

#[test]
fn a_stale_input_holds_zero_thrust_and_control_resumes_when_it_returns() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    step(&mut c, 1, ms(t0, 100));
    // The twist stops after step 1; the IMU goes on. Within input_timeout (0.5 s) the
    // last twist is still used, at the deadline of each step.
    for k in 2..=5 {
        let now = ms(t0, 100 * u64::from(k));
        c.on_imu(imu(k), now);
        c.on_observation(scan(k), now);
        let out = c.poll(now + Duration::from_millis(50));
        assert!(!is_zero(&setpoints(&out)[0].1), "step {k}: {out:?}");
    }
    // Step 7: the twist arrived 0.6 s ago and is not of this step.
    let now = ms(t0, 700);
    c.on_imu(imu(7), now);
    c.on_observation(scan(7), now);
    let out = c.poll(now + Duration::from_millis(50));
    assert_eq!(setpoints(&out), vec![(Some(stamp(7)), vec![0.0; 5])]);
    assert_eq!(
        logs(&out),
        ["zero thrust: dvl/twist: last message 0.65 s ago"]
    );
    // Step 8 holds too, without saying it again within WARN_PERIOD.
    let out = {
        c.on_imu(imu(8), ms(t0, 800));
        c.on_observation(scan(8), ms(t0, 800));
        c.poll(ms(t0, 850))
    };
    assert!(is_zero(&setpoints(&out)[0].1) && logs(&out).is_empty());
    // The twist returns: control resumes, and the node says so once.
    let out = step(&mut c, 9, ms(t0, 900));
    assert!(!is_zero(&setpoints(&out)[0].1));
    assert_eq!(logs(&out), [resumed(&c)]);
    let out = step(&mut c, 10, ms(t0, 1000));
    assert!(logs(&out).is_empty());
}

#[test]
fn an_unusable_observation_holds_zero_thrust_for_its_stamp() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    c.on_twist(twist(1), t0);
    c.on_imu(imu(1), t0);
    let mut bad = scan(1);
    if let SensorFrame::Scan(s) = &mut bad {
        s.ranges[2] = f32::NAN;
    }
    // Past WARN_PERIOD after the initial hold, so this one is said.
    let later = ms(t0, 6000);
    c.on_observation(bad, later);
    let out = c.poll(later);
    assert_eq!(setpoints(&out), vec![(Some(stamp(1)), vec![0.0; 5])]);
    let said = logs(&out).join("\n");
    assert!(
        said.starts_with("zero thrust: sonar/scan: ") && said.contains("NaN"),
        "{said}"
    );
}

#[test]
fn an_overtaken_observation_is_skipped_and_a_restarted_clock_is_taken() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    step(&mut c, 5, ms(t0, 100));
    let out = step(&mut c, 4, ms(t0, 150));
    assert!(setpoints(&out).is_empty(), "{out:?}");
    assert_eq!(
        logs(&out),
        [
            "sonar/scan stamped 0.400 s arrived after the one of 0.500 s: skipped, a newer \
          observation was already decided on"
        ]
    );
    // Older stamps more than a second later: a simulator that restarted.
    let out = step(&mut c, 1, ms(t0, 1300));
    assert_eq!(setpoints(&out).len(), 1);
    assert_eq!(setpoints(&out)[0].0, Some(stamp(1)));
}

#[test]
fn the_watchdog_repeats_zero_thrust_while_the_observations_stop() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    step(&mut c, 1, ms(t0, 100));
    assert_eq!(c.next_deadline(), ms(t0, 200), "a look every period");
    // Within input_timeout nothing is said or published.
    for t in [200, 300, 400, 500, 600] {
        assert!(c.poll(ms(t0, t)).is_empty(), "at {t} ms");
    }
    let out = c.poll(ms(t0, 700));
    assert_eq!(setpoints(&out), vec![(None, vec![0.0; 5])]);
    assert_eq!(
        logs(&out),
        ["zero thrust: sonar/scan: no observation for 0.60 s"]
    );
    // Repeated each period, said once per WARN_PERIOD.
    assert!(c.poll(ms(t0, 750)).is_empty(), "not before the next look");
    let out = c.poll(ms(t0, 800));
    assert_eq!(setpoints(&out), vec![(None, vec![0.0; 5])]);
    assert!(logs(&out).is_empty());
}

#[test]
fn a_reload_mid_episode_keeps_the_target_and_another_task_is_refused() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    c.poll(t0);
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    c.on_event(event(stamp(1), EpisodeEvent::WAYPOINT_REACHED, 0));
    step(&mut c, 1, ms(t0, 100));
    assert_eq!(c.runner().waypoint(), 1);
    let id = c.runner().model().id().to_owned();
    c.swap_model(Model::load(&shipped("obstacle.onnx")).unwrap());
    let out = c.poll(ms(t0, 150));
    assert_eq!(
        logs(&out),
        [format!("model {id} now in control (was {id})")]
    );
    assert_eq!(c.runner().waypoint(), 1, "the episode goes on");
    let mut reference = runner("obstacle.onnx");
    reference.waypoint_reached(0);
    let out = step(&mut c, 2, ms(t0, 200));
    assert_eq!(setpoints(&out)[0].1, want(&mut reference, 2));
    c.swap_model(Model::load(&shipped("pipeline.onnx")).unwrap());
    let said = logs(&c.poll(ms(t0, 250))).join("\n");
    assert!(
        said.contains(&format!("is not compatible with the running {id}: task"))
            && said.ends_with("; keeping the running model"),
        "{said}"
    );
    assert_eq!(c.runner().model().meta().task, Task::Obstacle);
}

/// A beacon fix stamped at step k's pose.
fn fix(k: u32, x: f64) -> PointStamped {
    PointStamped {
        header: Header::new(stamp(k), "girona500/base_link"),
        point: Point { x, y: 5.0, z: 0.0 },
    }
}

#[test]
fn a_silent_beacon_holds_zero_thrust_and_a_fix_brings_control_back() {
    let t0 = Instant::now();
    let mut c = core("obstacle_beacon.onnx", t0);
    assert!(c.wants_beacon());
    c.poll(t0);
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    // An episode starts without a fix: decisions go on for beacon_timeout (2 s).
    let out = step(&mut c, 1, ms(t0, 100));
    assert!(!is_zero(&setpoints(&out)[0].1), "{out:?}");
    let out = step(&mut c, 21, ms(t0, 2100));
    assert!(!is_zero(&setpoints(&out)[0].1), "2.0 s silent: {out:?}");
    let out = step(&mut c, 23, ms(t0, 2300));
    assert_eq!(setpoints(&out), vec![(Some(stamp(23)), vec![0.0; 5])]);
    assert_eq!(
        logs(&out),
        ["zero thrust: beacon/relative: no fix received in 2.20 s"]
    );
    // A fix and a non-finite one: the good one is taken, the bad one warned about.
    c.on_beacon_fix(fix(23, 30.0));
    c.on_beacon_fix(fix(23, f64::NAN));
    let out = step(&mut c, 24, ms(t0, 2400));
    assert!(!is_zero(&setpoints(&out)[0].1), "{out:?}");
    assert_eq!(
        logs(&out),
        [
            "beacon/relative: a fix with a non-finite point; message skipped",
            resumed(&c).as_str()
        ]
    );
    // Then silent again for longer than beacon_timeout: "for", not "received in".
    let out = step(&mut c, 50, ms(t0, 5000));
    assert_eq!(
        logs(&out),
        ["zero thrust: beacon/relative: no fix for 2.60 s"]
    );
}

#[test]
fn a_beacon_model_waits_for_the_receivers_progress_once_heard() {
    let t0 = Instant::now();
    let mut c = core("obstacle_beacon.onnx", t0);
    c.poll(t0);
    c.on_event(event(stamp(0), EpisodeEvent::RESET, 0));
    // No progress heard yet: not waited for.
    c.on_twist(twist(1), ms(t0, 100));
    c.on_imu(imu(1), ms(t0, 100));
    c.on_observation(scan(1), ms(t0, 100));
    assert_eq!(c.awaited(), None);
    assert_eq!(setpoints(&c.poll(ms(t0, 100))).len(), 1);
    c.on_beacon_progress(Header::new(stamp(1), ""), ms(t0, 101));
    // Heard: step 2 waits for the receiver to reach its stamp.
    c.on_twist(twist(2), ms(t0, 200));
    c.on_imu(imu(2), ms(t0, 200));
    c.on_observation(scan(2), ms(t0, 200));
    assert_eq!(c.awaited(), Some(Input::BeaconProgress));
    assert!(c.poll(ms(t0, 210)).is_empty());
    c.on_beacon_fix(fix(2, 29.0));
    c.on_beacon_progress(Header::new(stamp(2), ""), ms(t0, 220));
    assert_eq!(c.awaited(), None);
    assert_eq!(setpoints(&c.poll(ms(t0, 220))).len(), 1);
}

/// A message of a recorded graph run, decoded, with the recorder's arrival time.
enum Recorded {
    Scan(LaserScan),
    Twist(TwistStamped),
    Imu(Box<Imu>),
    Event(EpisodeEvent),
    Step(PolicyStep),
    Setpoints(Setpoints),
}

/// The bag's messages policy_node read or wrote, in arrival order (ns from the first).
fn recorded(bag: &str) -> Vec<(u64, Recorded)> {
    let reader = BagReader::open(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(bag)).unwrap();
    let mut out = Vec::new();
    let report = reader
        .read(|m| {
            let t = m.log_time_ns;
            let topic = m.topic().rsplit_once("/girona500/").map_or("", |(_, t)| t);
            let message = match topic {
                "sonar/scan" => Some(Recorded::Scan(cdr::decode(m.data).unwrap())),
                "dvl/twist" => Some(Recorded::Twist(cdr::decode(m.data).unwrap())),
                "imu/data" => Some(Recorded::Imu(Box::new(cdr::decode(m.data).unwrap()))),
                "episode/events" => Some(Recorded::Event(cdr::decode(m.data).unwrap())),
                "policy/step" => Some(Recorded::Step(cdr::decode(m.data).unwrap())),
                "thrusters/setpoints" => Some(Recorded::Setpoints(Setpoints::from_msg(
                    &cdr::decode::<Float64MultiArray>(m.data).unwrap(),
                ))),
                _ => None,
            };
            out.extend(message.map(|r| (t, r)));
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(report.problems.is_empty(), "{:?}", report.problems);
    out.sort_by_key(|(t, _)| *t);
    let first = out.first().map_or(0, |(t, _)| *t);
    out.into_iter().map(|(t, r)| (t - first, r)).collect()
}

#[test]
fn the_core_fed_a_recorded_run_decides_exactly_as_the_graph_did() {
    // bags/obstacle_stochastic: the obstacle model's stage 1 (obstacle_ideal.onnx,
    // shipped as obstacle.onnx when the bag was recorded), stochastic, seed 5000,
    // lockstep (sync_wait_s 2), as launch_scripts/obstacle_avoidance.sh runs it.
    let messages = recorded("../../bags/obstacle_stochastic");
    let t0 = Instant::now();
    let mut c = PolicyCore::new(
        Runner::new(
            Model::load(&shipped("obstacle_ideal.onnx")).unwrap(),
            Sampler::new(Mode::Stochastic, 5000),
        ),
        Settings {
            sync_wait: Duration::from_secs(2),
            ..settings()
        },
        Topics::relative(Task::Obstacle),
        t0,
    );
    let (mut steps, mut decided) = (Vec::new(), Vec::new());
    let (mut want_steps, mut want_decided) = (Vec::new(), Vec::new());
    let mut take = |out: Vec<Output>| {
        for o in out {
            match o {
                Output::Step(s) => steps.push(s),
                Output::Setpoints(s) if s.stamp.is_some() => decided.push(s),
                _ => {}
            }
        }
    };
    for (t, message) in messages {
        let now = t0 + Duration::from_nanos(t);
        while c.next_deadline() <= now {
            let due = c.next_deadline();
            take(c.poll(due));
        }
        match message {
            Recorded::Scan(s) => c.on_observation(SensorFrame::Scan(s), now),
            Recorded::Twist(m) => c.on_twist(m, now),
            Recorded::Imu(m) => c.on_imu(*m, now),
            Recorded::Event(e) => c.on_event(e),
            Recorded::Step(s) => want_steps.push(s),
            Recorded::Setpoints(s) => want_decided.extend(s.stamp.is_some().then_some(s)),
        }
        take(c.poll(now));
    }
    // The rules decide which inputs each step uses, so the observations are exact;
    // the model's arithmetic was another machine's (tract picks its kernels by CPU),
    // so its outputs agree to float rounding. A sample drawn out of step, or a
    // different input, would differ by far more.
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-5 * (1.0 + b.abs());
    assert!(
        want_steps.len() > 2000,
        "{} steps recorded",
        want_steps.len()
    );
    assert_eq!(steps.len(), want_steps.len());
    for (got, want) in steps.iter().zip(&want_steps) {
        let at = want.header.stamp;
        assert_eq!(got.header, want.header);
        assert_eq!(got.observation, want.observation, "observation at {at:?}");
        // The model's file was obstacle.onnx then: its version is what must agree.
        let version = |id: &str| id.split_once('@').map(|(_, v)| v.to_owned());
        assert_eq!(version(&got.model_id), version(&want.model_id));
        let outputs = |s: &PolicyStep| {
            let mut v = s.action.clone();
            v.extend([s.log_prob, s.value]);
            v
        };
        let (g, w) = (outputs(got), outputs(want));
        assert!(
            g.len() == w.len() && g.iter().zip(&w).all(|(a, b)| close(*a, *b)),
            "action, log-prob, value at {at:?}: {g:?} vs {w:?}"
        );
    }
    assert_eq!(decided.len(), want_decided.len(), "stamped setpoints");
    for (got, want) in decided.iter().zip(&want_decided) {
        assert_eq!(got.stamp, want.stamp);
        assert!(
            got.values
                .iter()
                .zip(&want.values)
                .all(|(a, b)| close(*a as f32, *b as f32)),
            "setpoints at {:?}: {:?} vs {:?}",
            want.stamp,
            got.values,
            want.values
        );
    }
}

#[test]
fn a_ping_without_bottom_lock_flies_on_the_last_velocity_then_holds_zero_thrust() {
    let t0 = Instant::now();
    let mut c = core("obstacle.onnx", t0);
    let mut reference = runner("obstacle.onnx");
    c.poll(t0);
    let lock_lost = |k: u32| {
        let mut t = twist(k);
        t.twist.linear = auv_msgs::geometry_msgs::Vector3 {
            x: f64::NAN,
            y: f64::NAN,
            z: f64::NAN,
        };
        t
    };
    // Past WARN_PERIOD after the initial hold, so the fail-safe is said.
    let out = step(&mut c, 1, ms(t0, 6100));
    assert_eq!(
        setpoints(&out),
        vec![(Some(stamp(1)), want(&mut reference, 1))]
    );
    // Steps 2..=11 without bottom lock: step 1's velocities, this step's gyro and heading.
    for k in 2..=11 {
        let now = ms(t0, 6000 + 100 * u64::from(k));
        c.on_twist(lock_lost(k), now);
        c.on_imu(imu(k), now);
        c.on_observation(scan(k), now);
        let out = c.poll(now);
        let held = Motion {
            surge_m_s: motion(1).surge_m_s,
            sway_m_s: motion(1).sway_m_s,
            ..motion(k)
        };
        let r = ranges(k);
        let expected = reference
            .step(Observation::Obstacle {
                stamp_ns: stamp(k).to_nanos() as u64,
                ranges: &r,
                motion: held,
                beacon: None,
            })
            .unwrap()
            .decision
            .setpoints
            .to_vec();
        assert_eq!(
            setpoints(&out),
            vec![(Some(stamp(k)), expected)],
            "step {k}"
        );
    }
    // Step 12: more than the 1 s hold: zero thrust, and why.
    let now = ms(t0, 7200);
    c.on_twist(lock_lost(12), now);
    c.on_imu(imu(12), now);
    c.on_observation(scan(12), now);
    let out = c.poll(now);
    assert_eq!(setpoints(&out), vec![(Some(stamp(12)), vec![0.0; 5])]);
    let said = logs(&out).join("\n");
    assert!(
        said.contains(
            "zero thrust: dvl/twist: no bottom lock for 1.10 s (velocities are held for 1 s)"
        ),
        "{said}"
    );
    // Lock again: decisions resume on the new ping.
    let out = step(&mut c, 13, ms(t0, 7300));
    assert_eq!(setpoints(&out).len(), 1);
    assert_ne!(setpoints(&out)[0].1, vec![0.0; 5]);
}

fn core_with_safety(safety: SafetySettings, t0: Instant) -> PolicyCore {
    PolicyCore::new(
        runner("obstacle.onnx"),
        Settings {
            safety,
            ..settings()
        },
        Topics::relative(Task::Obstacle),
        t0,
    )
}

/// COLA2's navigation at step k, `depth_m` deep, moving ahead at 0.3 m/s.
fn nav_sts(k: u32, depth_m: f64) -> NavSts {
    let mut n = NavSts {
        header: Header::new(stamp(k), "girona500/base_link"),
        altitude: -1.0,
        ..NavSts::default()
    };
    n.position.depth = depth_m;
    n.body_velocity.x = 0.3;
    n
}

fn nav_step(core: &mut PolicyCore, k: u32, depth_m: f64, now: Instant) -> Vec<Output> {
    core.on_navigation(&nav_sts(k, depth_m), now);
    core.on_observation(scan(k), now);
    core.poll(now)
}

#[test]
fn the_depth_envelope_cuts_decisions_beyond_it_and_gives_control_back_inside() {
    let t0 = Instant::now();
    let mut c = core_with_safety(
        SafetySettings {
            max_depth_m: Some(10.0),
            ..Default::default()
        },
        t0,
    );
    c.poll(t0);
    // Native navigation has no depth: the envelope cannot be checked.
    let out = step(&mut c, 0, ms(t0, 6000));
    assert!(is_zero(&setpoints(&out)[0].1));
    assert!(
        logs(&out)
            .iter()
            .any(|l| l.contains("no depth yet for the depth and altitude envelope")),
        "{:?}",
        logs(&out)
    );
    let out = nav_step(&mut c, 1, 5.0, ms(t0, 6100));
    let (stamp1, values) = &setpoints(&out)[0];
    assert_eq!(*stamp1, Some(stamp(1)));
    assert!(!is_zero(values), "inside the envelope the policy flies");
    assert!(logs(&out).contains(&resumed(&c)), "{:?}", logs(&out));
    let out = nav_step(&mut c, 2, 10.5, ms(t0, 6200));
    assert!(is_zero(&setpoints(&out)[0].1));
    assert!(
        logs(&out).contains(
            &"zero thrust: depth 10.50 m is beyond the envelope's 10.00 m (max_depth_m)".to_owned()
        ),
        "{:?}",
        logs(&out)
    );
    assert!(
        !out.iter().any(|o| matches!(o, Output::Step(_))),
        "a cut decision is not recorded as flown"
    );
    let out = nav_step(&mut c, 3, 9.5, ms(t0, 6300));
    assert!(!is_zero(&setpoints(&out)[0].1));
}

#[test]
fn the_slew_limit_slows_each_setpoint_by_the_observations_stamps() {
    let t0 = Instant::now();
    let rate = 1.0;
    let mut c = core_with_safety(
        SafetySettings {
            max_slew_per_s: Some(rate),
            ..Default::default()
        },
        t0,
    );
    let mut reference = runner("obstacle.onnx");
    let mut last = vec![0.0; 5];
    let (mut slowed, mut said) = (false, false);
    for k in 0..30 {
        let out = step(&mut c, k, ms(t0, 10 * u64::from(k)));
        let values = setpoints(&out).last().unwrap().1.clone();
        let wanted = want(&mut reference, k);
        for (i, (v, l)) in values.iter().zip(&last).enumerate() {
            // From the zero the node starts on (its first decision holds it: no
            // earlier stamp to measure from), 0.1 s per step at `rate`.
            assert!(
                (v - l).abs() <= rate * 0.1 + 1e-12,
                "step {k} thruster {i}: {l} -> {v}"
            );
        }
        slowed |= values != wanted;
        said |= logs(&out)
            .iter()
            .any(|l| l.starts_with("slew limit: setpoints slowed to 1 per s"));
        last = values;
    }
    assert!(
        slowed && said,
        "the shipped policy's first decisions change faster than 1 per second"
    );
}

#[test]
fn disabled_thrusters_get_zero_thrust_until_enabled_again() {
    let t0 = Instant::now();
    let mut c = core_with_safety(SafetySettings::default(), t0);
    c.poll(t0);
    let out = step(&mut c, 0, ms(t0, 100));
    assert!(!is_zero(&setpoints(&out)[0].1), "enabled at start");
    assert_eq!(
        c.on_thrusters_enabled(false),
        "thrusters disabled: zero thrust until ~/enable_thrusters"
    );
    assert_eq!(
        c.on_thrusters_enabled(false),
        "thrusters were already disabled"
    );
    for k in 1..4 {
        let out = step(&mut c, k, ms(t0, 100 + 100 * u64::from(k)));
        assert_eq!(
            setpoints(&out),
            vec![(Some(stamp(k)), vec![0.0; 5])],
            "step {k}"
        );
        assert!(
            !out.iter().any(|o| matches!(o, Output::Step(_))),
            "a cut decision is not recorded as flown"
        );
        if k == 1 {
            assert!(
                logs(&out).contains(
                    &"zero thrust: thrusters disabled (~/disable_thrusters) until ~/enable_thrusters"
                        .to_owned()
                ),
                "{:?}",
                logs(&out)
            );
        }
    }
    assert_eq!(
        c.on_thrusters_enabled(true),
        "thrusters enabled: the policy is in control from its next decision"
    );
    let out = step(&mut c, 4, ms(t0, 600));
    assert!(!is_zero(&setpoints(&out)[0].1));
    assert!(logs(&out).contains(&resumed(&c)), "{:?}", logs(&out));
}

#[test]
fn the_altitude_envelope_cuts_decisions_near_the_seabed_while_the_altitude_is_known() {
    let t0 = Instant::now();
    let mut c = core_with_safety(
        SafetySettings {
            min_altitude_m: Some(2.0),
            ..Default::default()
        },
        t0,
    );
    c.poll(t0);
    let at = |k: u32, altitude_m: f32| {
        let mut n = nav_sts(k, 5.0);
        n.altitude = altitude_m;
        n
    };
    let mut fly = |k: u32, altitude_m: f32| {
        let now = ms(t0, 100 * u64::from(k + 1));
        c.on_navigation(&at(k, altitude_m), now);
        c.on_observation(scan(k), now);
        c.poll(now)
    };
    let out = fly(0, 3.0);
    assert!(
        !is_zero(&setpoints(&out)[0].1),
        "above the floor the policy flies"
    );
    let out = fly(1, 1.5);
    assert!(is_zero(&setpoints(&out)[0].1));
    assert!(
        logs(&out).contains(
            &"zero thrust: altitude 1.50 m is below the envelope's 2.00 m (min_altitude_m)"
                .to_owned()
        ),
        "{:?}",
        logs(&out)
    );
    assert!(!out.iter().any(|o| matches!(o, Output::Step(_))));
    // COLA2's NavSts says -1 when the DVL has no altitude: unknown is not a cut.
    let out = fly(2, -1.0);
    assert!(!is_zero(&setpoints(&out)[0].1));
    let out = fly(3, 2.5);
    assert!(!is_zero(&setpoints(&out)[0].1));
}

#[test]
fn stale_cola2_navigation_holds_zero_thrust_until_it_returns() {
    let t0 = Instant::now();
    let nav = "/girona500/navigator/navigation".to_owned();
    let topics = Topics {
        twist: nav.clone(),
        imu: nav,
        ..Topics::relative(Task::Obstacle)
    };
    let mut c = PolicyCore::new(runner("obstacle.onnx"), settings(), topics, t0);
    c.poll(t0);
    let out = nav_step(&mut c, 1, 5.0, ms(t0, 100));
    assert!(!is_zero(&setpoints(&out)[0].1));
    // The navigator stops after step 1; the sonar goes on. Past input_timeout (0.5 s)
    // the node holds zero thrust and names the topic.
    let now = ms(t0, 700);
    c.on_observation(scan(7), now);
    let out = c.poll(now + Duration::from_millis(50));
    assert_eq!(setpoints(&out), vec![(Some(stamp(7)), vec![0.0; 5])]);
    assert_eq!(
        logs(&out),
        ["zero thrust: /girona500/navigator/navigation: last message 0.65 s ago"]
    );
    let out = nav_step(&mut c, 8, 5.0, ms(t0, 800));
    assert!(!is_zero(&setpoints(&out)[0].1));
    assert_eq!(logs(&out), [resumed(&c)]);
}

/// `policy_node decide --json` on `picture` at surge 0.3 m/s, heading 0.3 rad, after
/// `warmup` frames: (surge action, yaw action, value).
fn decide(picture: &std::path::Path, warmup: u32) -> (f32, f32, f32) {
    let heading = 0.3f64.to_degrees().to_string();
    let warmup = warmup.to_string();
    let args: Vec<std::ffi::OsString> = vec![
        "--model".into(),
        shipped("pipeline.onnx").into(),
        "--warmup".into(),
        warmup.into(),
        "--surge".into(),
        "0.3".into(),
        "--heading".into(),
        heading.into(),
        picture.into(),
    ];
    let rows = steps::decide_json(&args);
    let number = |v: &serde_json::Value| v.as_f64().unwrap() as f32;
    let row = &rows[0];
    (
        number(&row["action"]["surge"]),
        number(&row["action"]["yaw"]),
        number(&row["value"]),
    )
}

#[test]
fn decide_on_a_picture_makes_the_nodes_decision_on_that_frame() {
    let picture =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/images/camera_clear.png");
    let image = auv_msgs::image_file::read(&picture).unwrap();
    let warmup = 3;
    // The node's core, given the picture as camera/image_raw warmup + 1 times with the
    // vehicle at 0.3 m/s surge and heading 0.3 rad (steps::imu's), not turning.
    let t0 = Instant::now();
    let topics = Topics::relative(Task::Pipeline);
    let mut c = PolicyCore::new(runner("pipeline.onnx"), settings(), topics, t0);
    c.poll(t0);
    let mut decided = None;
    for k in 0..=warmup {
        let now = ms(t0, 100 * u64::from(k + 1));
        let mut t = twist(k);
        t.twist.linear.x = 0.3;
        t.twist.linear.y = 0.0;
        t.twist.angular.z = 0.0;
        let mut i = imu(k);
        i.angular_velocity.z = 0.0;
        c.on_twist(t, now);
        c.on_imu(i, now);
        let mut frame = image.clone();
        frame.header = Header::new(stamp(k), "girona500/camera");
        c.on_observation(SensorFrame::Image(frame), now);
        decided = c.poll(now).into_iter().find_map(|o| match o {
            Output::Step(s) => Some(s),
            _ => None,
        });
    }
    let node = decided.expect("the core decided on the frame");
    assert_eq!(
        decide(&picture, warmup),
        (node.action[0], node.action[1], node.value),
        "decide and the node's core differ on {}",
        picture.display()
    );
    // The same frame as a JPEG (quality 90): read through the image crate, nearly
    // the same decision.
    let jpeg = std::env::temp_dir().join(format!("auv_decide_{}.jpg", std::process::id()));
    let mut file = std::io::BufWriter::new(std::fs::File::create(&jpeg).unwrap());
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut file, 90)
        .encode(
            &image.data,
            image.width,
            image.height,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    drop(file);
    let (surge, yaw, _) = decide(&jpeg, warmup);
    std::fs::remove_file(&jpeg).unwrap();
    assert!(
        (surge - node.action[0]).abs() < 0.02 && (yaw - node.action[1]).abs() < 0.02,
        "JPEG: surge {surge}, yaw {yaw}; PNG: {:?}",
        node.action
    );
}
