//! Every rule of girona_sim, on its core with time injected and no process started
//! (docs/architecture.md's simulator table): lockstep steps only on a command
//! stamped at the current sim time, says why it drops the others, and re-publishes
//! the state when none comes; real time steps on schedule and re-anchors when far
//! behind; a stale command means zero thrust and its return is said; an invalid one
//! keeps the last safe command; an episode's end spends the next step on the reset,
//! and max_episodes stops the node.

use auv_msgs::auv::EpisodeEvent;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::setpoints::Setpoints;
use auv_sim::core::{Interface, Mode, Output, Received, Settings, SimCore, State};
use auv_sim::ros::{Frames, odometry};
use auv_sim::{Command, Scenario, Simulator};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn scenario(timeout_s: f64) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/maze_simple.yaml");
    let mut s = Scenario::load(&path).unwrap();
    s.spec.episode.timeout_s = timeout_s;
    s
}

fn settings(mode: Mode) -> Settings {
    Settings {
        mode,
        interface: Interface::Native,
        seed: 3,
        setpoint_timeout_ns: 200_000_000,
        auto_reset: true,
        max_episodes: 0,
        command_topic: "thrusters/setpoints".to_owned(),
    }
}

fn core(mode: Mode, timeout_s: f64, t0: Instant) -> SimCore {
    core_with(settings(mode), timeout_s, t0)
}

fn core_with(settings: Settings, timeout_s: f64, t0: Instant) -> SimCore {
    let (sim, reset) = Simulator::new(scenario(timeout_s), settings.seed).unwrap();
    SimCore::new(sim, &reset, Frames::for_robot("girona500"), settings, t0)
}

const FORWARD: [f64; 5] = [0.8, 0.8, 0.0, 0.0, 0.0];

fn command(stamp_ns: Option<i64>, values: &[f64]) -> Received {
    Received::setpoints(
        &Setpoints {
            stamp: stamp_ns.map(Time::from_nanos),
            values: values.to_vec(),
        }
        .to_msg(),
    )
}

fn states(out: &[Output]) -> Vec<&State> {
    out.iter()
        .filter_map(|o| match o {
            Output::State(s) => Some(s.as_ref()),
            _ => None,
        })
        .collect()
}

fn events(out: &[Output]) -> Vec<&EpisodeEvent> {
    out.iter()
        .filter_map(|o| match o {
            Output::Event(e) => Some(e),
            _ => None,
        })
        .collect()
}

fn warnings(out: &[Output]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Output::Log(log::Level::Warn, line) => Some(line.clone()),
            _ => None,
        })
        .collect()
}

fn sim_s(s: &State) -> f64 {
    s.clock.clock.as_secs_f64()
}

fn ms(t0: Instant, ms: u64) -> Instant {
    t0 + Duration::from_millis(ms)
}

#[test]
fn the_first_poll_publishes_the_reset_before_the_first_state() {
    let t0 = Instant::now();
    let mut c = core(Mode::Fast, 60.0, t0);
    let out = c.poll(t0).unwrap();
    let kinds: Vec<&str> = out
        .iter()
        .filter_map(|o| match o {
            Output::Event(_) => Some("event"),
            Output::State(_) => Some("state"),
            _ => None,
        })
        .collect();
    // The start's RESET and state, then the fast mode's first step.
    assert_eq!(kinds, ["event", "state", "state"]);
    assert_eq!(events(&out)[0].kind, EpisodeEvent::RESET);
}

#[test]
fn lockstep_steps_only_on_the_command_of_the_current_time() {
    let t0 = Instant::now();
    let timeout = Duration::from_secs(2);
    let mut c = core(Mode::Lockstep { timeout }, 60.0, t0);
    let out = c.poll(t0).unwrap();
    assert_eq!(states(&out).len(), 1, "the start's state only");
    assert!(c.awaits_command());
    assert_eq!(c.next_deadline(t0), t0 + timeout);
    // Unstamped, ahead, and invalid commands are refused, saying why; none steps.
    c.on_command(command(None, &FORWARD));
    c.on_command(command(Some(500_000_000), &FORWARD));
    c.on_command(command(Some(0), &[f64::NAN, 0.0, 0.0, 0.0, 0.0]));
    let out = c.poll(ms(t0, 10)).unwrap();
    assert!(states(&out).is_empty(), "{out:?}");
    let said = warnings(&out);
    assert_eq!(said.len(), 3, "{said:?}");
    assert!(said[0].starts_with("lockstep: unstamped command on thrusters/setpoints ignored"));
    assert_eq!(
        said[1],
        "lockstep: command stamped 0.500 s is ahead of sim time 0.000 s; ignored"
    );
    assert!(
        said[2].starts_with("thrusters/setpoints: ")
            && said[2].ends_with("; keeping the last safe command"),
        "{}",
        said[2]
    );
    assert!(c.awaits_command());
    // The command of t = 0 steps to 0.1 s, as the library does with it.
    c.on_command(command(Some(0), &FORWARD));
    assert!(!c.awaits_command());
    let out = c.poll(ms(t0, 20)).unwrap();
    let got = states(&out);
    assert_eq!(got.len(), 1);
    assert!((sim_s(got[0]) - 0.1).abs() < 1e-9);
    let (mut reference, _) = Simulator::new(scenario(60.0), 3).unwrap();
    reference.step(Command::Setpoints(&FORWARD)).unwrap();
    assert_eq!(
        got[0].odometry,
        odometry(&reference, &Frames::for_robot("girona500"))
    );
    // A command for the past is dropped (at debug level); the wait restarted at
    // the step, and without a command by then the state is published again.
    c.on_command(command(Some(0), &FORWARD));
    assert!(c.awaits_command());
    let out = c.poll(ms(t0, 2019)).unwrap();
    assert!(
        states(&out).is_empty() && warnings(&out).is_empty(),
        "{out:?}"
    );
    let out = c.poll(ms(t0, 2020)).unwrap();
    assert_eq!(
        warnings(&out),
        [
            "lockstep: no command stamped 0.100 s on thrusters/setpoints within 2.0 s; \
          re-publishing the state and waiting"
        ]
    );
    assert!(
        (sim_s(states(&out)[0]) - 0.1).abs() < 1e-9,
        "the same state"
    );
}

#[test]
fn realtime_steps_on_schedule_and_reanchors_when_far_behind() {
    let t0 = Instant::now();
    // Twice real time: a 0.1 s control period every 50 ms.
    let mut c = core(Mode::Realtime { rate_factor: 2.0 }, 60.0, t0);
    c.poll(t0).unwrap();
    assert_eq!(c.next_deadline(t0), ms(t0, 50));
    assert!(c.poll(ms(t0, 49)).unwrap().is_empty());
    let out = c.poll(ms(t0, 50)).unwrap();
    assert!((sim_s(states(&out)[0]) - 0.1).abs() < 1e-9);
    assert_eq!(c.next_deadline(t0), ms(t0, 100));
    // 5 s late: one step now, and the schedule counts from here.
    let late = ms(t0, 5100);
    let out = c.poll(late).unwrap();
    assert_eq!(warnings(&out), ["5.0 s behind real time x2: re-anchoring"]);
    assert_eq!(states(&out).len(), 1);
    // Counted from the state it re-anchored at (0.1 s), the next is 0.3 s.
    assert_eq!(c.next_deadline(late), late + Duration::from_millis(100));
}

#[test]
fn a_stale_command_means_zero_thrust_and_its_return_is_said() {
    let t0 = Instant::now();
    let mut c = core(Mode::Fast, 60.0, t0);
    c.poll(t0).unwrap();
    c.on_command(command(None, &FORWARD));
    let out = c.poll(t0).unwrap();
    let said: Vec<&Output> = out
        .iter()
        .filter(
            |o| matches!(o, Output::Log(log::Level::Info, l) if l.contains("thrusters enabled")),
        )
        .collect();
    assert_eq!(said.len(), 1, "{out:?}");
    // setpoint_timeout_s is 0.2 s of sim time: the command serves two more steps.
    for _ in 0..2 {
        assert!(warnings(&c.poll(t0).unwrap()).is_empty());
    }
    let out = c.poll(t0).unwrap();
    assert_eq!(
        warnings(&out),
        ["no command on thrusters/setpoints for more than 0.2 s: zero thrust until they return"]
    );
    // Surge and sway at zero (the scenario's depth hold drives the heave thrusters).
    let horizontal = |c: &SimCore| {
        let s = c.simulator().applied_setpoints();
        [s[0], s[1], s[4]]
    };
    assert_eq!(horizontal(&c), [0.0; 3]);
    // An invalid command is refused; the vehicle stays on zero thrust.
    c.on_command(command(None, &[1.0, 1.0]));
    let out = c.poll(t0).unwrap();
    assert_eq!(warnings(&out).len(), 1, "{out:?}");
    assert_eq!(horizontal(&c), [0.0; 3]);
}

#[test]
fn an_episode_end_spends_the_next_step_on_the_reset_and_max_episodes_stops() {
    let t0 = Instant::now();
    let mut c = core_with(
        Settings {
            max_episodes: 2,
            ..settings(Mode::Fast)
        },
        0.5,
        t0,
    );
    let mut all = c.poll(t0).unwrap();
    for _ in 0..30 {
        let out = c.poll(t0).unwrap();
        let stop = out.contains(&Output::Stop);
        all.extend(out);
        if stop {
            break;
        }
    }
    let kinds: Vec<(u8, u32, f64)> = events(&all)
        .iter()
        .map(|e| (e.kind, e.episode_id, e.header.stamp.as_secs_f64()))
        .collect();
    let round = |v: Vec<(u8, u32, f64)>| -> Vec<(u8, u32, i64)> {
        v.into_iter()
            .map(|(k, id, t)| (k, id, (t * 10.0).round() as i64))
            .collect()
    };
    // Episode 0 times out at 0.5 s; the next step (0.6 s) is episode 1's RESET; it
    // times out 0.5 s later and the node stops.
    assert_eq!(
        round(kinds),
        [
            (EpisodeEvent::RESET, 0, 0),
            (EpisodeEvent::TIMEOUT, 0, 5),
            (EpisodeEvent::RESET, 1, 6),
            (EpisodeEvent::TIMEOUT, 1, 11),
        ]
    );
    assert_eq!(all.last(), Some(&Output::Stop));
    assert!(c.poll(t0).unwrap().is_empty(), "stopped");
}

#[test]
fn a_reset_request_starts_the_next_episode_at_the_next_step() {
    let t0 = Instant::now();
    let mut c = core(Mode::Fast, 60.0, t0);
    c.poll(t0).unwrap();
    assert_eq!(
        c.on_reset_request(),
        "episode 1 (seed 4) starts at the next control step"
    );
    let out = c.poll(t0).unwrap();
    let e = events(&out);
    assert_eq!(e.len(), 1);
    assert_eq!((e[0].kind, e[0].episode_id), (EpisodeEvent::RESET, 1));
    assert_eq!(c.simulator().episode().id, 1);
}

#[test]
fn cola2_disabled_thrusters_get_zero_thrust_until_enabled_again() {
    let t0 = Instant::now();
    let origin = auv_sim::navigator::LatLon {
        latitude_deg: 41.7781,
        longitude_deg: 3.0326,
    };
    let mut c = core_with(
        Settings {
            interface: Interface::Cola2 { origin },
            ..settings(Mode::Fast)
        },
        60.0,
        t0,
    );
    let cola2 = auv_msgs::cola2_msgs::Setpoints {
        setpoints: FORWARD.to_vec(),
        ..Default::default()
    };
    let applied = |c: &SimCore| c.simulator().applied_setpoints()[0];
    c.on_command(Received::cola2_setpoints(&cola2));
    assert!(
        states(&c.poll(t0).unwrap())
            .iter()
            .all(|s| s.nav_sts.is_some())
    );
    assert_eq!(applied(&c), 0.8);
    assert_eq!(
        c.on_thrusters_enabled(false),
        "thrusters disabled: zero thrust until enable_thrusters"
    );
    c.on_command(Received::cola2_setpoints(&cola2));
    c.poll(t0).unwrap();
    assert_eq!(applied(&c), 0.0, "disabled: the command is not flown");
    assert_eq!(c.on_thrusters_enabled(true), "thrusters enabled");
    c.on_command(Received::cola2_setpoints(&cola2));
    c.poll(t0).unwrap();
    assert_eq!(applied(&c), 0.8);
}
