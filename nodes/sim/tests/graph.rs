//! girona_sim in a DDS graph (inside the private network namespace of
//! launch_scripts/test.sh): lockstep against the library, rclpy teleop and monitor,
//! and the fail-safe handling of stale and bad setpoints.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_runtime::{
    DiscoveryRange, NodeConfig, Publisher, RosArgs, RosEnv, RosNode, Shutdown, Subscriber, qos,
};
use auv_sim::ros::{Frames, odometry};
use auv_sim::{Command, Scenario, Simulator};
use auv_tests::harness::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const SIM: &str = env!("CARGO_BIN_EXE_girona_sim");

fn scenario(name: &str) -> PathBuf {
    repo_root().join("scenarios").join(name)
}

fn girona_sim(domain: u16, params: &[&str]) -> std::process::Command {
    let mut cmd = ros_command(SIM, domain);
    cmd.arg("--ros-args");
    for p in params {
        cmd.args(["-p", p]);
    }
    cmd
}

/// A driver node in this test process, on `domain`: ground truth in, setpoints out.
fn driver(domain: u16) -> (RosNode, Subscriber<Odometry>, Publisher<Float64MultiArray>) {
    let config = NodeConfig {
        name: "test_driver",
        namespace: "/girona500",
        params: vec![],
    };
    let env = RosEnv {
        domain_id: domain,
        range: DiscoveryRange::Localhost,
    };
    let args = RosArgs::parse(Vec::new()).unwrap();
    let mut node = RosNode::start(config, args, env, Shutdown::default()).unwrap();
    let odom = node
        .subscriber::<Odometry>("ground_truth/odometry", qos::reliable(10))
        .unwrap();
    let out = node
        .publisher::<Float64MultiArray>("thrusters/setpoints", qos::reliable(10))
        .unwrap();
    (node, odom, out)
}

/// The setpoints of step k of the lockstep run: a turning, accelerating manoeuvre.
fn setpoints(k: usize) -> Vec<f64> {
    let t = k as f64 * 0.1;
    vec![
        0.9,
        0.4 + 0.5 * (0.3 * t).sin(),
        0.0,
        0.0,
        0.3 * (0.2 * t).cos(),
    ]
}

#[test]
fn lockstep_over_dds_gives_the_library_trajectory() {
    require_private_netns();
    let domain = fresh_domain();
    let world = scenario("maze_rocks.yaml");
    let steps = 150;
    let sim = Guard::spawn(
        "girona_sim",
        &mut girona_sim(
            domain,
            &[
                "mode:=lockstep",
                &format!("scenario:={}", world.display()),
                "seed:=7",
                "lockstep_timeout_s:=0.5",
            ],
        ),
    );
    let (node, odom, out) = driver(domain);
    let mut received: Vec<Odometry> = Vec::new();
    let started = Instant::now();
    node.run_until_stopped(async {
        while received.len() < steps {
            let Some(msg) = odom.recv_timeout(Duration::from_secs(20)).await.unwrap() else {
                panic!("no odometry for 20 s after {} steps", received.len());
            };
            // The simulator re-publishes a state nobody answered yet: answer once.
            if received
                .last()
                .is_some_and(|m| m.header.stamp == msg.header.stamp)
            {
                continue;
            }
            let k = received.len();
            received.push(msg.clone());
            let command = Setpoints {
                stamp: Some(msg.header.stamp),
                values: setpoints(k),
            };
            out.publish(command.to_msg()).unwrap();
        }
    })
    .unwrap();
    let wall = started.elapsed();
    drop(sim);

    let (mut lib, _) = Simulator::new(Scenario::load(&world).unwrap(), 7).unwrap();
    let frames = Frames::for_robot("girona500");
    let mut resets = 0;
    let mut pending = false;
    for (k, got) in received.iter().enumerate() {
        let expected = odometry(&lib, &frames);
        assert_eq!(got, &expected, "step {k} differs from the library run");
        if pending {
            // girona_sim spends the step after an episode's end on the reset.
            lib.step(Command::Setpoints(&[0.0; 5])).unwrap();
            let seed = 7 + u64::from(lib.episode().id) + 1;
            lib.reset(seed).unwrap();
            resets += 1;
            pending = false;
        } else {
            let events = lib.step(Command::Setpoints(&setpoints(k))).unwrap();
            pending = events
                .iter()
                .any(|e| e.kind != auv_sim::EventKind::WaypointReached);
        }
    }
    let last = &received[steps - 1];
    eprintln!(
        "lockstep: {steps} control steps ({resets} auto resets) identical to the library run, \
         {:.0} steps/s over DDS; final position ({:.2}, {:.2}) m",
        steps as f64 / wall.as_secs_f64(),
        last.pose.pose.position.x,
        last.pose.pose.position.y
    );
    assert_eq!(
        last.header.stamp,
        Time::from_nanos((steps as i64 - 1) * 100_000_000)
    );
    assert!(
        resets >= 1,
        "the manoeuvre hits a rock in maze_rocks: reset path covered"
    );
}

#[test]
fn rclpy_teleop_drives_girona_sim_and_sees_its_topics() {
    require_private_netns();
    let domain = fresh_domain();
    let world = scenario("open_water.yaml");
    let sim = Guard::spawn(
        "girona_sim",
        &mut girona_sim(domain, &[&format!("scenario:={}", world.display())]),
    );
    let mut py = ros_command(venv_python(), domain);
    py.arg(repo_root().join("tests/python/sim_rclpy.py"))
        .args(["drive", "5", "1,1,0,0,0"]);
    let out = Guard::spawn("rclpy sim_rclpy drive", &mut py).wait(Duration::from_secs(60));
    let sim_out = sim.interrupt(Duration::from_secs(10));
    let v = json_summary("rclpy", &out);
    eprintln!("rclpy saw: {v}");
    for (topic, n) in v["counts"].as_object().unwrap() {
        assert!(n.as_u64().unwrap() >= 20, "rclpy got only {n} on {topic}");
    }
    let odom = &v["odometry"];
    assert_eq!(odom["frame_id"], "world");
    assert_eq!(odom["child_frame_id"], "girona500/base_link");
    // Full surge from rclpy drives the vehicle east (its start heading) in ENU.
    let moved = odom["moved_m"].as_array().unwrap();
    assert!(moved[0].as_f64().unwrap() > 2.0, "{moved:?}");
    assert!(moved[1].as_f64().unwrap().abs() < 0.01, "{moved:?}");
    assert!(odom["u_m_s"].as_f64().unwrap() > 0.8);
    assert!((v["imu_accel_z"].as_f64().unwrap() - 9.81).abs() < 0.5);
    assert_eq!(v["reset"][0], true, "{}", describe("girona_sim", &sim_out));
    assert!(
        v["reset"][1].as_str().unwrap().starts_with("episode 1"),
        "{}",
        v["reset"]
    );
    let log = String::from_utf8_lossy(&sim_out.stderr);
    assert!(
        log.contains("commands on /girona500/thrusters/setpoints arriving"),
        "{log}"
    );
}

/// Surge speed from odometry over `wall` while `publish` runs every 50 ms.
fn speeds(
    node: &RosNode,
    odom: &Subscriber<Odometry>,
    wall: Duration,
    mut publish: impl FnMut(),
) -> Vec<f64> {
    let mut u = Vec::new();
    let end = Instant::now() + wall;
    node.run_until_stopped(async {
        while Instant::now() < end {
            publish();
            while let Some(m) = odom.try_recv().unwrap() {
                u.push(m.twist.twist.linear.x);
            }
            smol::Timer::after(Duration::from_millis(50)).await;
        }
    });
    u
}

#[test]
fn stale_or_bad_setpoints_fail_safe() {
    require_private_netns();
    let domain = fresh_domain();
    let world = scenario("open_water.yaml");
    let sim = Guard::spawn(
        "girona_sim",
        &mut girona_sim(
            domain,
            &[
                &format!("scenario:={}", world.display()),
                "rate_factor:=2.0",
                "setpoint_timeout_s:=1.0",
            ],
        ),
    );
    let (node, odom, out) = driver(domain);
    let send = |values: &[f64]| {
        out.publish(Float64MultiArray::vector("thrusters", values.to_vec()))
            .unwrap();
    };
    let (full, nan, short) = (
        [1.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, f64::NAN, 0.0, 0.0, 0.0],
        [1.0, 1.0],
    );
    let wall = Duration::from_millis;
    let _ = speeds(&node, &odom, wall(1500), || {});
    let ramp = speeds(&node, &odom, wall(4000), || send(&full));
    // Bursts of refused commands shorter than the timeout (0.5 s of wall time is 1 s
    // of sim time at rate 2): the last safe command stays.
    let nan_burst = speeds(&node, &odom, wall(300), || send(&nan));
    let _ = speeds(&node, &odom, wall(500), || send(&full));
    let short_burst = speeds(&node, &odom, wall(300), || send(&short));
    // Refused for longer than the timeout: zero thrust, the vehicle coasts down.
    let nan_stream = speeds(&node, &odom, wall(2500), || send(&nan));
    let back = speeds(&node, &odom, wall(2000), || send(&full));
    let silent = speeds(&node, &odom, wall(2500), || {});
    let log = sim.interrupt(Duration::from_secs(10));
    let stderr = String::from_utf8_lossy(&log.stderr);
    let last = |v: &[f64]| *v.last().expect("odometry arrived");
    let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!(
        "surge speed [m/s]: full {:.2}, NaN burst min {:.2}, short burst min {:.2}, \
         NaN stream {:.2}, back {:.2}, silent {:.2}",
        last(&ramp),
        min(&nan_burst),
        min(&short_burst),
        last(&nan_stream),
        last(&back),
        last(&silent)
    );
    assert!(last(&ramp) > 1.3, "{ramp:?}");
    assert!(min(&nan_burst) > last(&ramp) - 0.02, "{nan_burst:?}");
    assert!(min(&short_burst) > last(&ramp) - 0.02, "{short_burst:?}");
    assert!(last(&nan_stream) < 0.6 * last(&ramp), "{nan_stream:?}");
    assert!(last(&back) > 1.2, "recovers when commands return: {back:?}");
    assert!(last(&silent) < 0.6 * last(&back), "{silent:?}");
    assert!(
        stderr.contains("setpoint 1 (surge_starboard) is NaN"),
        "{stderr}"
    );
    assert!(stderr.contains("2 setpoints for 5 thrusters"), "{stderr}");
    assert_eq!(
        stderr.matches("zero thrust until they return").count(),
        2,
        "{stderr}"
    );
    assert!(stderr.matches("thrusters enabled").count() >= 2, "{stderr}");
}
