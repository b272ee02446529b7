//! reward_node in a graph (inside the private network namespace of
//! launch_scripts/test.sh): obstacle rewards equal the library's for the same inputs,
//! bad inputs are warned about without a crash or a wrong reward, and in pipeline
//! mode with girona_sim and camera_publisher the centre lines follow the camera's
//! ground truth.

use auv_msgs::auv::{CenterLine, EpisodeEvent, Reward};
use auv_msgs::geometry_msgs::{Point, PointStamped, TwistStamped};
use auv_msgs::sensor_msgs::{Image, LaserScan};
use auv_msgs::std_msgs::Header;
use auv_reward::reward::obstacle::{ObstacleRewardParams, ObstacleStep, obstacle_reward};
use auv_runtime::{Publisher, RosNode, Subscriber, qos};
use auv_tests::harness::*;
use std::collections::BTreeMap;
use std::time::Duration;
use steps::{scan, stamp, twist};

mod steps;

fn reward_node(domain: u16, params: &[&str]) -> std::process::Command {
    let mut cmd = ros_command(env!("CARGO_BIN_EXE_reward_node"), domain);
    cmd.arg("--ros-args");
    for p in params {
        cmd.args(["-p", p]);
    }
    cmd
}

/// reward_node started with `params` in a fresh domain, the test's own node there,
/// and its dvl/twist publisher (every mode reads the twist).
fn fed_reward_node(params: &[&str]) -> (Guard, RosNode, Publisher<TwistStamped>) {
    require_private_netns();
    let domain = fresh_domain();
    let child = Guard::spawn("reward_node", &mut reward_node(domain, params));
    let mut node = test_node("reward_test", domain);
    let twists = node
        .publisher::<TwistStamped>("dvl/twist", qos::reliable(10))
        .unwrap();
    (child, node, twists)
}

/// The rewards received (by stamp, ns) once `count` came or 5 s passed, then
/// reward_node stopped cleanly and its log.
fn rewards_then_stop(
    node: &RosNode,
    rewards: &Subscriber<Reward>,
    count: usize,
    child: Guard,
) -> (BTreeMap<i64, Reward>, String) {
    let mut got = BTreeMap::new();
    wait_for(node, Duration::from_secs(5), || {
        while let Ok(Some(r)) = rewards.try_recv() {
            got.insert(r.header.stamp.to_nanos(), r);
        }
        got.len() >= count
    });
    let out = child.interrupt(Duration::from_secs(10));
    assert!(out.status.success(), "{}", describe("reward_node", &out));
    (got, String::from_utf8_lossy(&out.stderr).into_owned())
}

fn event(k: u32, kind: u8) -> EpisodeEvent {
    EpisodeEvent {
        header: Header::new(stamp(k), ""),
        kind,
        waypoint_index: 1,
        episode_id: 0,
    }
}

#[test]
fn obstacle_rewards_equal_the_library_and_bad_scans_give_none() {
    let (child, mut node, twists) = fed_reward_node(&[
        "mode:=obstacle",
        "obstacle.arrival_bonus:=7.5",
        "twist_timeout_s:=0.05",
    ]);
    let scans = node
        .publisher::<LaserScan>("sonar/scan", qos::reliable(10))
        .unwrap();
    let events = node
        .publisher::<EpisodeEvent>("episode/events", qos::reliable(100))
        .unwrap();
    let rewards = node
        .subscriber::<Reward>("reward", qos::reliable(100))
        .unwrap();
    assert!(
        wait_for(&node, Duration::from_secs(20), || {
            scans.subscription_count(&node) > 0 && rewards.publisher_count(&node) > 0
        }),
        "reward_node did not match"
    );
    let params = ObstacleRewardParams {
        arrival_bonus: 7.5,
        ..Default::default()
    };
    // Step k's ranges; step 5 sees something at 0.2 m (collision), step 8 has a NaN.
    let ranges = |k: u32| -> Vec<f32> {
        match k {
            5 => vec![4.0, 0.2, 6.0, 7.0, 8.0],
            8 => vec![4.0, f32::NAN, 6.0, 7.0, 8.0],
            _ => vec![1.0 + k as f32, 2.0, f32::INFINITY, 4.0, 5.0],
        }
    };
    let mut expected = BTreeMap::new();
    for k in 1..=12u32 {
        // Steps 10 and 11 have no twist within 50 ms: no reward.
        if k != 10 && k != 11 {
            twists.publish(twist(k)).unwrap();
        }
        if k == 3 {
            events
                .publish(event(3, EpisodeEvent::WAYPOINT_REACHED))
                .unwrap();
        }
        if k == 7 {
            events.publish(event(7, EpisodeEvent::COLLISION)).unwrap();
        }
        std::thread::sleep(Duration::from_millis(30));
        scans.publish(scan(k, ranges(k))).unwrap();
        let r: Vec<f64> = ranges(k).iter().map(|&r| f64::from(r)).collect();
        let t = twist(k).twist;
        let step = ObstacleStep {
            ranges: &r,
            max_range_m: 10.0,
            surge_m_s: t.linear.x,
            sway_m_s: t.linear.y,
            yaw_rate_rad_s: t.angular.z,
            waypoint_reached: k == 3,
            hull_collision: k == 7,
            beacon_progress_m: 0.0,
        };
        if k != 8 && k != 10 && k != 11 {
            expected.insert(
                stamp(k).to_nanos(),
                obstacle_reward(&params, &step).unwrap(),
            );
        }
        std::thread::sleep(Duration::from_millis(120));
    }
    let (got, log) = rewards_then_stop(&node, &rewards, expected.len(), child);
    let stamps_got: Vec<i64> = got.keys().copied().collect();
    let stamps_expected: Vec<i64> = expected.keys().copied().collect();
    assert_eq!(stamps_got, stamps_expected, "{log}");
    for (s, terms) in &expected {
        let r = &got[s];
        assert!(
            (r.total - terms.total).abs() < 1e-6,
            "stamp {s}: {r:?} vs {terms:?}"
        );
        let names: Vec<&str> = r.terms.iter().map(|t| t.name.as_str()).collect();
        let want: Vec<&str> = terms.terms.iter().map(|t| t.name).collect();
        assert_eq!(names, want);
    }
    assert_eq!(
        got[&stamp(3).to_nanos()].terms[2].value,
        7.5,
        "arrival bonus"
    );
    assert_eq!(got[&stamp(5).to_nanos()].total, -20.0, "sonar collision");
    assert_eq!(
        got[&stamp(7).to_nanos()].total,
        -20.0,
        "hull collision event"
    );
    assert!(log.contains("sonar range is NaN"), "{log}");
    assert!(log.contains("no twist within 50 ms"), "{log}");
    assert!(log.contains("fresh again"), "{log}");
}

/// A beacon fix `range_m` dead ahead, stamped like step `k`.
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

#[test]
fn the_approach_term_folds_beacon_fixes_with_the_episode_events() {
    approach_legs(false);
}

#[test]
fn the_approach_term_waits_for_the_receivers_progress() {
    approach_legs(true);
}

/// Feeds reward_node eight steps of fixes and events and checks each step's approach
/// term. With `progress`, the fixes are followed by beacon/progress, `sync_wait_s` is
/// 1 s, and step 6's fix comes 200 ms after its scan (four times the default wait),
/// yet counts in step 6; without, it comes 10 ms after.
fn approach_legs(progress: bool) {
    let mut params = vec!["mode:=obstacle", "obstacle.approach_per_m:=2.0"];
    if progress {
        params.push("sync_wait_s:=1.0");
    }
    let (child, mut node, twists) = fed_reward_node(&params);
    let scans = node
        .publisher::<LaserScan>("sonar/scan", qos::reliable(10))
        .unwrap();
    let fixes = node
        .publisher::<PointStamped>("beacon/relative", qos::reliable(10))
        .unwrap();
    let progressed = node
        .publisher::<Header>("beacon/progress", qos::reliable(10))
        .unwrap();
    let events = node
        .publisher::<EpisodeEvent>("episode/events", qos::reliable(100))
        .unwrap();
    let rewards = node
        .subscriber::<Reward>("reward", qos::reliable(100))
        .unwrap();
    assert!(
        wait_for(&node, Duration::from_secs(20), || {
            scans.subscription_count(&node) > 0
                && fixes.subscription_count(&node) > 0
                && progressed.subscription_count(&node) > 0
                && rewards.publisher_count(&node) > 0
        }),
        "reward_node did not match"
    );
    let tell = |k: u32| {
        if progress {
            progressed
                .publish(Header::new(stamp(k), "girona500/base_link"))
                .unwrap();
        }
    };
    tell(0);
    // Step k's fix range, m, and the range closed that its reward pays for (as the
    // trainer's environment counts it): step 3 has no fix (a dropout), a waypoint is
    // reached at step 4 (a new pinger), step 5 also gets a late fix of the old
    // pinger, step 6's fix comes after its scan, and step 7 starts a new episode.
    let legs: [(u32, Option<f64>, f64); 8] = [
        (1, Some(10.0), 0.0),
        (2, Some(9.5), 0.5),
        (3, None, 0.0),
        (4, Some(20.0), 0.0),
        (5, Some(19.0), 1.0),
        (6, Some(18.5), 0.5),
        (7, Some(5.0), 0.0),
        (8, Some(4.0), 1.0),
    ];
    for &(k, range, _) in &legs {
        twists.publish(twist(k)).unwrap();
        match k {
            4 => events
                .publish(event(4, EpisodeEvent::WAYPOINT_REACHED))
                .unwrap(),
            7 => events.publish(event(7, EpisodeEvent::RESET)).unwrap(),
            _ => {}
        }
        if let (Some(r), false) = (range, k == 6) {
            fixes.publish(fix(k, r)).unwrap();
        }
        if k == 5 {
            fixes.publish(fix(3, 1.0)).unwrap();
        }
        if k != 6 {
            tell(k);
        }
        std::thread::sleep(Duration::from_millis(30));
        scans
            .publish(scan(k, vec![4.0, 5.0, 6.0, 7.0, 8.0]))
            .unwrap();
        if k == 6 {
            std::thread::sleep(Duration::from_millis(if progress { 200 } else { 10 }));
            fixes.publish(fix(6, 18.5)).unwrap();
            tell(6);
        }
        std::thread::sleep(Duration::from_millis(150));
    }
    let (got, log) = rewards_then_stop(&node, &rewards, legs.len(), child);
    assert!(log.contains("beacon/relative (approach term)"), "{log}");
    for &(k, _, closed_m) in &legs {
        let r = got
            .get(&stamp(k).to_nanos())
            .unwrap_or_else(|| panic!("no reward for step {k}: {got:?}\n{log}"));
        let approach = r.terms.iter().find(|t| t.name == "approach");
        assert_eq!(
            approach.map(|t| t.value),
            Some(2.0 * closed_m),
            "step {k}: {r:?}\n{log}"
        );
    }
}

/// A bright vertical bar on a dark field, in `encoding` (rgb8, bgr8, rgba8, mono8).
fn bar_image(k: u32, encoding: &str) -> Image {
    let (w, h) = (160u32, 120u32);
    let channels = match encoding {
        "mono8" => 1,
        "rgba8" => 4,
        _ => 3,
    };
    let mut data = Vec::new();
    for _ in 0..h {
        for x in 0..w {
            let v = if (70..90).contains(&x) { 40u8 } else { 200 };
            data.extend(std::iter::repeat_n(v, channels));
        }
    }
    Image {
        header: Header::new(stamp(k), "girona500/camera_optical"),
        height: h,
        width: w,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: w * channels as u32,
        data,
    }
}

#[test]
fn every_accepted_encoding_works_and_bad_images_are_named() {
    let (child, mut node, twists) = fed_reward_node(&["mode:=pipeline", "debug_image:=true"]);
    let images = node
        .publisher::<Image>("camera/image_raw", qos::reliable(10))
        .unwrap();
    let lines = node
        .subscriber::<CenterLine>("hough/center_line", qos::reliable(50))
        .unwrap();
    let rewards = node
        .subscriber::<Reward>("reward", qos::reliable(50))
        .unwrap();
    let debug = node
        .subscriber::<Image>("hough/debug_image", qos::reliable(50))
        .unwrap();
    assert!(
        wait_for(&node, Duration::from_secs(20), || {
            images.subscription_count(&node) > 0 && debug.publisher_count(&node) > 0
        }),
        "reward_node did not match"
    );
    let mut frames: Vec<Image> = ["rgb8", "bgr8", "rgba8", "mono8"]
        .iter()
        .enumerate()
        .map(|(i, e)| bar_image(i as u32 + 1, e))
        .collect();
    let mut bad = bar_image(5, "rgb8");
    bad.encoding = "rgb16".into();
    frames.push(bad);
    let mut bad = bar_image(6, "rgb8");
    bad.data.truncate(1000);
    frames.push(bad);
    let mut bad = bar_image(7, "rgb8");
    bad.step = 100;
    frames.push(bad);
    frames.push(bar_image(8, "bgr8"));
    for f in &frames {
        let k = (f.header.stamp.to_nanos() / 100_000_000) as u32;
        twists.publish(twist(k)).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        images.publish(f.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let (mut got_lines, mut got_rewards, mut got_debug) = (Vec::new(), Vec::new(), Vec::new());
    wait_for(&node, Duration::from_secs(5), || {
        while let Ok(Some(l)) = lines.try_recv() {
            got_lines.push(l);
        }
        while let Ok(Some(r)) = rewards.try_recv() {
            got_rewards.push(r);
        }
        while let Ok(Some(d)) = debug.try_recv() {
            got_debug.push(d);
        }
        got_lines.len() >= 5 && got_rewards.len() >= 5 && got_debug.len() >= 5
    });
    let out = child.interrupt(Duration::from_secs(10));
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{}", describe("reward_node", &out));
    let seen: Vec<i64> = got_lines
        .iter()
        .map(|l| l.header.stamp.to_nanos() / 100_000_000)
        .collect();
    assert_eq!(seen, [1, 2, 3, 4, 8], "{log}");
    for l in &got_lines {
        // The bar spans pixel corners 70..90 of 160: x = 80, the image centre.
        assert!(
            l.detected && (l.rho - 80.0).abs() <= 1.0 && l.theta.abs() < 0.02,
            "{l:?}"
        );
        assert!(l.distance_to_center <= 1.0, "{l:?}");
    }
    assert_eq!(got_rewards.len(), 5);
    for r in &got_rewards {
        // u = 0.1 k m/s straight along the pipe, on the centre line.
        let k = r.header.stamp.to_nanos() as f64 / 1e8;
        assert!((r.total - 0.1 * k).abs() < 0.01, "{r:?}");
    }
    assert!(
        got_debug
            .iter()
            .all(|d| d.encoding == "rgb8" && d.data.len() == 160 * 120 * 3)
    );
    // The first bad image is reported at once, with the problem named.
    assert!(
        log.contains("unsupported image encoding \"rgb16\""),
        "{log}"
    );
}

#[test]
fn pipeline_mode_follows_the_camera_ground_truth() {
    require_private_netns();
    let domain = fresh_domain();
    let scenario = repo_root().join("scenarios/pipeline_straight.yaml");
    let scenario_param = format!("scenario:={}", scenario.display());
    let mut sim = ros_command(workspace_binary("girona_sim"), domain);
    sim.args(["--ros-args", "-p", &scenario_param]);
    let sim = Guard::spawn("girona_sim", &mut sim);
    let mut camera = ros_command(workspace_binary("camera_publisher"), domain);
    camera.args(["--ros-args", "-p", &scenario_param]);
    let camera = Guard::spawn("camera_publisher", &mut camera);
    let child = Guard::spawn("reward_node", &mut reward_node(domain, &["mode:=pipeline"]));
    let mut node = test_node("reward_test", domain);
    let lines = node
        .subscriber::<CenterLine>("hough/center_line", qos::reliable(100))
        .unwrap();
    let truths = node
        .subscriber::<CenterLine>("camera/center_line_truth", qos::reliable(100))
        .unwrap();
    let rewards = node
        .subscriber::<Reward>("reward", qos::reliable(100))
        .unwrap();
    let (mut got, mut truth, mut got_rewards) = (BTreeMap::new(), BTreeMap::new(), 0);
    wait_for(&node, Duration::from_secs(30), || {
        while let Ok(Some(l)) = lines.try_recv() {
            got.insert(l.header.stamp.to_nanos(), l);
        }
        while let Ok(Some(t)) = truths.try_recv() {
            truth.insert(t.header.stamp.to_nanos(), t);
        }
        while let Ok(Some(_)) = rewards.try_recv() {
            got_rewards += 1;
        }
        got.len() >= 30
    });
    let out = child.interrupt(Duration::from_secs(10));
    drop(camera);
    drop(sim);
    assert!(out.status.success(), "{}", describe("reward_node", &out));
    assert!(got.len() >= 30, "{} centre lines", got.len());
    assert!(
        got_rewards + 3 >= got.len(),
        "{got_rewards} rewards for {} lines",
        got.len()
    );
    let mut matched = 0;
    for (s, l) in &got {
        let Some(t) = truth.get(s) else { continue };
        assert!(t.detected && l.detected, "{l:?} vs {t:?}");
        let dtheta = (l.theta - t.theta)
            .abs()
            .min(std::f64::consts::PI - (l.theta - t.theta).abs());
        assert!(dtheta < 3f64.to_radians(), "{l:?} vs {t:?}");
        assert!(
            (l.distance_to_center - t.distance_to_center).abs() < 8.0,
            "{l:?} vs {t:?}"
        );
        matched += 1;
    }
    assert!(
        matched + 3 >= got.len(),
        "{matched} of {} matched a truth",
        got.len()
    );
}
