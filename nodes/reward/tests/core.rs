//! Every rule of reward_node, on its core with time injected and no process started
//! (docs/architecture.md's reward table): a reward waits for the twist of its stamp
//! and takes the closest one within the timeout, or gives none and says so; events
//! count in the reward of the scan of their stamp, not before; a bad scan or frame
//! gives no reward; the approach term waits for the beacon receiver's progress (or
//! its fix) and folds fixes with the events; a lost pipe is announced.

use auv_msgs::auv::{EpisodeEvent, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Point, PointStamped};
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::Image;
use auv_msgs::std_msgs::Header;
use auv_reward::RewardConfig;
use auv_reward::core::{Input, Output, RewardCore, Settings, Topics};
use auv_reward::reward::obstacle::{ObstacleStep, obstacle_reward};
use std::time::{Duration, Instant};
use steps::{scan, stamp, twist};

mod steps;

fn settings() -> Settings {
    Settings {
        twist_timeout: Duration::from_millis(50),
        sync_wait: Duration::from_millis(50),
        debug_image: false,
        progress_period: None,
    }
}

fn ms(t0: Instant, ms: u64) -> Instant {
    t0 + Duration::from_millis(ms)
}

fn ranges(k: u32) -> Vec<f32> {
    vec![1.0 + k as f32, 2.0, f32::INFINITY, 4.0, 5.0]
}

fn scan_sensor(k: u32, ranges: Vec<f32>) -> SensorFrame {
    SensorFrame::Scan(scan(k, ranges))
}

fn event(at: Time, kind: u8) -> EpisodeEvent {
    EpisodeEvent {
        header: Header::new(at, ""),
        kind,
        waypoint_index: 1,
        episode_id: 0,
    }
}

fn rewards(out: &[Output]) -> Vec<Reward> {
    out.iter()
        .filter_map(|o| match o {
            Output::Reward(r) => Some(r.clone()),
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

/// The library's obstacle reward for step k with twist `tk` and these events.
fn expected(config: &RewardConfig, k: u32, tk: u32, reached: bool, collision: bool) -> f64 {
    let r: Vec<f64> = ranges(k).iter().map(|&r| f64::from(r)).collect();
    let t = twist(tk).twist;
    let step = ObstacleStep {
        ranges: &r,
        max_range_m: 10.0,
        surge_m_s: t.linear.x,
        sway_m_s: t.linear.y,
        yaw_rate_rad_s: t.angular.z,
        waypoint_reached: reached,
        hull_collision: collision,
        beacon_progress_m: 0.0,
    };
    obstacle_reward(&config.obstacle, &step).unwrap().total
}

fn obstacle_core(config: &RewardConfig, t0: Instant) -> RewardCore {
    RewardCore::obstacle(config, settings(), Topics::relative(false), t0)
}

#[test]
fn a_reward_waits_for_its_twist_and_gives_none_without_a_fresh_one() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    // The scan first: the reward waits for the twist of its stamp.
    c.on_sensor(scan_sensor(1, ranges(1)), ms(t0, 100));
    assert_eq!(c.awaited(), Some(Input::Twist));
    assert_eq!(c.next_deadline(), Some(ms(t0, 150)));
    assert!(c.poll(ms(t0, 120)).is_empty());
    c.on_twist(twist(1), ms(t0, 130));
    let out = c.poll(ms(t0, 130));
    let got = rewards(&out);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].header.stamp, stamp(1));
    assert_eq!(got[0].total, expected(&config, 1, 1, false, false));
    // Step 2's twist never comes: at the deadline, step 1's is 100 ms away (more than
    // twist_timeout_s): no reward, and the node says so.
    c.on_sensor(scan_sensor(2, ranges(2)), ms(t0, 200));
    let out = c.poll(ms(t0, 250));
    assert!(rewards(&out).is_empty());
    assert_eq!(
        logs(&out),
        [format!(
            "dvl/twist: no twist within 50 ms of stamp {} (last at {}); no reward",
            stamp(2),
            stamp(1)
        )]
    );
    // A twist 30 ms from the stamp is close enough; "fresh again" once.
    let mut near = twist(3);
    near.header.stamp = Time::from_nanos(stamp(3).to_nanos() + 30_000_000);
    c.on_twist(near, ms(t0, 300));
    c.on_sensor(scan_sensor(3, ranges(3)), ms(t0, 300));
    let out = c.poll(ms(t0, 300));
    assert_eq!(
        rewards(&out)[0].total,
        expected(&config, 3, 3, false, false)
    );
    assert_eq!(logs(&out), ["dvl/twist: fresh again"]);
}

#[test]
fn events_count_in_the_reward_of_the_scan_of_their_stamp() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    // Both arrive early: the waypoint is reached at step 2, the collision at step 4.
    c.on_event(event(stamp(0), EpisodeEvent::RESET));
    c.on_event(event(stamp(2), EpisodeEvent::WAYPOINT_REACHED));
    c.on_event(event(stamp(4), EpisodeEvent::COLLISION));
    for k in 1..=5 {
        c.on_twist(twist(k), ms(t0, 100 * u64::from(k)));
        c.on_sensor(scan_sensor(k, ranges(k)), ms(t0, 100 * u64::from(k)));
        let got = rewards(&c.poll(ms(t0, 100 * u64::from(k))));
        assert_eq!(got.len(), 1, "step {k}");
        assert_eq!(
            got[0].total,
            expected(&config, k, k, k == 2, k == 4),
            "step {k}"
        );
    }
}

/// A busy node reads the next episode's RESET before it rewards the last scan of the
/// episode that RESET ends (CI met it in replay): that scan keeps its arrival bonus,
/// and the new episode's first scan gets none.
#[test]
fn the_last_scan_of_an_episode_keeps_its_events_when_the_next_reset_is_read_first() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    c.on_event(event(stamp(2), EpisodeEvent::WAYPOINT_REACHED));
    c.on_event(event(stamp(2), EpisodeEvent::DONE));
    c.on_event(event(stamp(3), EpisodeEvent::RESET));
    for k in 2..=3 {
        c.on_twist(twist(k), ms(t0, 100));
    }
    for k in 2..=3 {
        c.on_sensor(scan_sensor(k, ranges(k)), ms(t0, 100));
        let got = rewards(&c.poll(ms(t0, 100)));
        assert_eq!(got.len(), 1, "step {k}");
        assert_eq!(
            got[0].total,
            expected(&config, k, k, k == 2, false),
            "step {k}"
        );
    }
}

#[test]
fn a_bad_scan_gives_no_reward_and_says_which_topic() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    c.on_twist(twist(1), t0);
    c.on_sensor(scan_sensor(1, vec![4.0, f32::NAN, 6.0, 7.0, 8.0]), t0);
    let out = c.poll(t0);
    assert!(rewards(&out).is_empty());
    let said = logs(&out).join("\n");
    assert!(
        said.starts_with("sonar/scan: ")
            && said.contains("NaN")
            && said.ends_with("no reward for it"),
        "{said}"
    );
    c.on_twist(twist(2), ms(t0, 100));
    c.on_sensor(scan_sensor(2, ranges(2)), ms(t0, 100));
    let out = c.poll(ms(t0, 100));
    assert_eq!(rewards(&out).len(), 1);
    assert_eq!(logs(&out), ["sonar/scan: usable input again"]);
}

fn fix(k: u32, range_m: f64) -> PointStamped {
    PointStamped {
        header: Header::new(stamp(k), "girona500/base_link"),
        point: Point {
            x: range_m,
            y: 0.0,
            z: 0.0,
        },
    }
}

fn approach_config() -> RewardConfig {
    let mut config = RewardConfig::default();
    config.obstacle.approach_per_m = 1.0;
    config
}

/// The approach term of a reward.
fn approach(r: &Reward) -> f64 {
    r.terms
        .iter()
        .find(|t| t.name == "approach")
        .map_or(f64::NAN, |t| t.value)
}

#[test]
fn the_approach_term_waits_for_the_receiver_and_folds_fixes_with_the_events() {
    let config = approach_config();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    assert!(c.wants_beacon());
    c.on_event(event(stamp(0), EpisodeEvent::RESET));
    // A receiver that does not tell its progress: the reward waits for its fix.
    c.on_twist(twist(1), ms(t0, 100));
    c.on_beacon_fix(fix(0, 30.0), ms(t0, 100));
    c.on_sensor(scan_sensor(1, ranges(1)), ms(t0, 100));
    assert_eq!(c.awaited(), Some(Input::BeaconFix));
    c.on_beacon_fix(fix(1, 29.0), ms(t0, 110));
    let out = c.poll(ms(t0, 110));
    assert_eq!(approach(&rewards(&out)[0]), 1.0, "30 -> 29 m closed");
    // Once heard, the progress is waited for instead.
    c.on_beacon_progress(Header::new(stamp(1), ""), ms(t0, 120));
    c.on_twist(twist(2), ms(t0, 200));
    c.on_sensor(scan_sensor(2, ranges(2)), ms(t0, 200));
    assert_eq!(c.awaited(), Some(Input::BeaconProgress));
    // The waypoint is reached at step 2's state: the fix after it starts a new leg
    // (towards the next pinger), so only the fix before it closes range.
    c.on_event(event(
        Time::from_nanos(stamp(2).to_nanos() - 50_000_000),
        EpisodeEvent::WAYPOINT_REACHED,
    ));
    c.on_beacon_fix(fix(2, 60.0), ms(t0, 205));
    c.on_beacon_progress(Header::new(stamp(2), ""), ms(t0, 206));
    assert_eq!(c.awaited(), None);
    let got = rewards(&c.poll(ms(t0, 206)));
    assert_eq!(approach(&got[0]), 0.0, "a new leg starts at 60 m");
    c.on_twist(twist(3), ms(t0, 300));
    c.on_beacon_fix(fix(3, 58.5), ms(t0, 300));
    c.on_beacon_progress(Header::new(stamp(3), ""), ms(t0, 300));
    c.on_sensor(scan_sensor(3, ranges(3)), ms(t0, 300));
    let got = rewards(&c.poll(ms(t0, 300)));
    assert_eq!(approach(&got[0]), 1.5);
}

#[test]
fn a_silent_beacon_is_reported_and_its_return_too() {
    let config = approach_config();
    let t0 = Instant::now();
    let mut c = obstacle_core(&config, t0);
    c.on_beacon_progress(Header::new(stamp(30), ""), t0);
    c.on_twist(twist(30), t0);
    c.on_sensor(scan_sensor(30, ranges(30)), t0);
    let out = c.poll(t0);
    assert_eq!(rewards(&out).len(), 1, "the reward is given, approach 0");
    assert_eq!(
        logs(&out),
        [format!(
            "beacon/relative: no beacon fix in the 2 s before stamp {:?}; approach term 0 \
             until one comes",
            stamp(30)
        )]
    );
    c.on_beacon_fix(fix(30, 10.0), ms(t0, 100));
    c.on_beacon_progress(Header::new(stamp(31), ""), ms(t0, 100));
    c.on_twist(twist(31), ms(t0, 100));
    c.on_sensor(scan_sensor(31, ranges(31)), ms(t0, 100));
    assert_eq!(logs(&c.poll(ms(t0, 100))), ["beacon/relative: fixes again"]);
}

/// A 160x120 frame with a dark vertical bar (a pipe) at `x0..x0+20` on bright water.
fn bar_image(k: u32, x0: usize, encoding: &str) -> Image {
    let (w, h) = (160usize, 120usize);
    let mut data = Vec::with_capacity(w * h * 3);
    for _ in 0..h {
        for x in 0..w {
            let v = if (x0..x0 + 20).contains(&x) {
                40u8
            } else {
                200
            };
            data.extend([v, v, v]);
        }
    }
    Image {
        header: Header::new(stamp(k), "girona500/camera"),
        height: h as u32,
        width: w as u32,
        encoding: encoding.to_owned(),
        is_bigendian: 0,
        step: 3 * w as u32,
        data,
    }
}

#[test]
fn a_frame_gives_its_centre_line_at_once_and_its_reward_with_the_twist() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = RewardCore::pipeline(
        &config,
        Settings {
            debug_image: true,
            ..settings()
        },
        Topics::relative(true),
        t0,
    )
    .unwrap();
    c.on_sensor(SensorFrame::Image(bar_image(1, 70, "rgb8")), t0);
    assert_eq!(c.awaited(), Some(Input::Twist));
    let out = c.poll(t0);
    let line = out.iter().find_map(|o| match o {
        Output::CenterLine(l) => Some(l.clone()),
        _ => None,
    });
    let line = line.expect("a centre line before the twist");
    assert!(line.detected, "{line:?}");
    assert!(
        out.iter()
            .any(|o| matches!(o, Output::DebugImage(i) if i.encoding == "rgb8"))
    );
    assert!(rewards(&out).is_empty());
    c.on_twist(twist(1), ms(t0, 10));
    let got = rewards(&c.poll(ms(t0, 10)));
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].header.stamp, stamp(1));
    // A frame in an encoding no one decodes: no line, no reward, the encoding named.
    c.on_sensor(SensorFrame::Image(bar_image(2, 70, "rgb16")), ms(t0, 100));
    let out = c.poll(ms(t0, 100));
    assert!(out.iter().all(|o| matches!(o, Output::Log(..))), "{out:?}");
    let said = logs(&out).join("\n");
    assert!(
        said.contains("unsupported image encoding \"rgb16\""),
        "{said}"
    );
}

#[test]
fn a_pipe_out_of_view_is_announced_as_lost() {
    let config = RewardConfig::default();
    let t0 = Instant::now();
    let mut c = RewardCore::pipeline(&config, settings(), Topics::relative(true), t0).unwrap();
    c.on_event(EpisodeEvent {
        episode_id: 4,
        ..event(stamp(0), EpisodeEvent::RESET)
    });
    let mut lost = None;
    // Frames of bare water: after the configured number of frames without a pipe,
    // PIPELINE_LOST is published with the frame's stamp and the episode.
    for k in 1..=100u32 {
        let mut water = bar_image(k, 0, "rgb8");
        water.data.fill(200);
        c.on_twist(twist(k), ms(t0, 100 * u64::from(k)));
        c.on_sensor(SensorFrame::Image(water), ms(t0, 100 * u64::from(k)));
        let out = c.poll(ms(t0, 100 * u64::from(k)));
        if let Some(e) = out.iter().find_map(|o| match o {
            Output::Event(e) => Some(e.clone()),
            _ => None,
        }) {
            assert_eq!(rewards(&out).len(), 1, "the frame's reward too");
            lost = Some((k, e));
            break;
        }
    }
    let (k, e) = lost.expect("PIPELINE_LOST within 100 frames of water");
    assert_eq!(e.kind, EpisodeEvent::PIPELINE_LOST);
    assert_eq!(e.header.stamp, stamp(k));
    assert_eq!(e.episode_id, 4);
}
