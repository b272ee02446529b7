//! Vehicle tracks: one lockstep episode flown over DDS with the odometry it recorded,
//! and how far it strays from the track the trainer's in-process evaluation flies for
//! the same seed.

use crate::echo;
use crate::harness::{
    describe, fresh_domain, record_topics, require_private_netns, spawn_node, test_node, wait_for,
};
use auv_bag::BagReader;
use auv_msgs::RosMessage;
use auv_msgs::cdr;
use auv_msgs::cola2_msgs::{self, NavSts};
use auv_msgs::geometry_msgs::{PointStamped, TwistStamped};
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::{Image, Imu, LaserScan};
use auv_msgs::std_msgs::Header;
use auv_runtime::{RosNode, qos};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

/// Every message of type `M` in a bag, in log-time order.
pub fn messages<M: RosMessage>(bag: &Path) -> Vec<M> {
    let mut out = Vec::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if m.type_name() == M::TYPE_NAME {
                out.push(cdr::decode::<M>(m.data).unwrap());
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    out
}

/// Odometry positions of a bag by stamp: ns -> (x, y), m.
pub fn odometry_track(bag: &Path) -> BTreeMap<i64, (f64, f64)> {
    messages::<Odometry>(bag)
        .into_iter()
        .map(|o| {
            let p = o.pose.pose.position;
            (o.header.stamp.to_nanos(), (p.x, p.y))
        })
        .collect()
}

/// The graph's distance from each (sim time s, x m, y m) of `track` at the same stamp:
/// (mean m, worst m, time of the worst s). Panics when a stamp has no odometry.
pub fn track_errors(
    graph: &BTreeMap<i64, (f64, f64)>,
    track: &[(f64, f64, f64)],
) -> (f64, f64, f64) {
    let mut worst = (0.0, 0.0);
    let mut sum = 0.0;
    for &(t, x, y) in track {
        let stamp = (t * 1e9).round() as i64;
        let &(gx, gy) = graph
            .get(&stamp)
            .unwrap_or_else(|| panic!("no odometry stamped {stamp} ns in the graph's bag"));
        let e = (gx - x).hypot(gy - y);
        sum += e;
        if e > worst.1 {
            worst = (t, e);
        }
    }
    (sum / track.len().max(1) as f64, worst.1, worst.0)
}

/// What one lockstep episode over DDS left: girona_sim's log (then the other nodes'),
/// the recorded track, and on the COLA2 interface how many messages of each COLA2
/// topic rclpy decoded to the values sent.
pub struct GraphEpisode {
    pub log: String,
    pub track: BTreeMap<i64, (f64, f64)>,
    pub rclpy: BTreeMap<String, usize>,
}

impl GraphEpisode {
    /// How many episode events of `kind` (as girona_sim logs them: `Done`,
    /// `WaypointReached`, ...) the episode had.
    pub fn count(&self, kind: &str) -> usize {
        let sim = self.log.split("\n--- ").next().unwrap_or_default();
        sim.matches(&format!(": {kind} (")).count()
    }
}

/// The vehicle software a lockstep episode's girona_sim and policy_node speak.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// dvl/twist + imu/data in, thrusters/setpoints out.
    Native,
    /// COLA2's navigator/navigation in, controller/thruster_setpoints out.
    Cola2,
    /// COLA2's navigator/navigation in, controller/body_velocity_req out (girona_sim's
    /// velocity controller flies it).
    Cola2Velocity,
}

impl Interface {
    /// The policy_node and girona_sim parameters that select it.
    fn params(self) -> (Vec<String>, Vec<String>) {
        let cola2 = String::from("interface:=cola2");
        match self {
            Interface::Native => (Vec::new(), Vec::new()),
            Interface::Cola2 => (
                vec![cola2.clone(), "output:=cola2_setpoints".into()],
                vec![cola2],
            ),
            Interface::Cola2Velocity => (
                vec![cola2.clone(), "output:=body_velocity_req".into()],
                vec![cola2, "command_input:=body_velocity".into()],
            ),
        }
    }

    /// The COLA2 topics rclpy watches: the navigation and the command.
    fn cola2_topics(self) -> Vec<&'static str> {
        let command = match self {
            Interface::Native => return Vec::new(),
            Interface::Cola2 => "/girona500/controller/thruster_setpoints",
            Interface::Cola2Velocity => "/girona500/controller/body_velocity_req",
        };
        vec!["/girona500/navigator/navigation", command]
    }
}

/// Flies one lockstep episode of `scenario` seeded `seed` in the private namespace:
/// the `sensors` nodes (given the same scenario and seed) and policy_node with
/// `model` (waiting for the twist and IMU of each observation as long as girona_sim
/// waits for it) start first, then bag_record on the odometry and girona_sim, which
/// must finish within `timeout`. On the COLA2 interface bag_record also keeps COLA2's
/// topics, and rclpy (echo_graph.py) watches them from before the start: every
/// message it decoded must be one sent.
pub fn lockstep_episode(
    scenario: &Path,
    seed: u64,
    sensors: &[&str],
    model: &Path,
    timeout: Duration,
) -> GraphEpisode {
    lockstep_episode_on(Interface::Native, scenario, seed, sensors, model, timeout)
}

/// [`lockstep_episode`] with girona_sim and policy_node on `interface`.
pub fn lockstep_episode_on(
    interface: Interface,
    scenario: &Path,
    seed: u64,
    sensors: &[&str],
    model: &Path,
    timeout: Duration,
) -> GraphEpisode {
    require_private_netns();
    let domain = fresh_domain();
    let node = |name: &str, params: &[String]| spawn_node(name, domain, params);
    let world = [
        format!("scenario:={}", scenario.display()),
        format!("seed:={seed}"),
    ];
    let sensor_nodes: Vec<_> = sensors.iter().map(|s| node(s, &world)).collect();
    let (policy_interface, sim_interface) = interface.params();
    let mut policy_params = vec![
        format!("model:={}", model.display()),
        "sync_wait_s:=2.0".into(),
    ];
    policy_params.extend(policy_interface);
    let policy = node("policy_node", &policy_params);
    let bag = std::env::temp_dir().join(format!("auv_lockstep_{}_{}", std::process::id(), domain));
    let _ = std::fs::remove_dir_all(&bag);
    let mut topics = vec!["/girona500/ground_truth/odometry"];
    let json = bag.with_extension("json");
    let watched = interface.cola2_topics();
    let rclpy = (!watched.is_empty()).then(|| {
        topics.extend(&watched);
        echo::start(domain, 0, &json, &watched)
    });
    let recorder = record_topics(domain, &bag, &topics);
    wait_for_loop(domain, sensors, interface, Duration::from_secs(60));
    let mut sim_params = world.to_vec();
    sim_params.extend(["mode:=lockstep".into(), "max_episodes:=1".into()]);
    sim_params.extend(sim_interface);
    let out = node("girona_sim", &sim_params).wait(timeout);
    assert!(out.status.success(), "{}", describe("girona_sim", &out));
    // rclpy leaves before the recorder, so the bag holds every message rclpy got.
    let theirs = rclpy.map(|r| echo::finish(r, &json, true, Duration::from_secs(20)));
    let recorded = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded.status.success(),
        "{}",
        describe("bag_record", &recorded)
    );
    let track = odometry_track(&bag);
    let rclpy = theirs.map_or_else(BTreeMap::new, |theirs| {
        let mut ours = echo::recorded(&bag);
        ours.retain(|topic, _| watched.contains(&topic.as_str()));
        echo::assert_decoded_as_recorded(&ours, &theirs)
    });
    let _ = std::fs::remove_dir_all(&bag);
    let _ = std::fs::remove_file(&json);
    let mut log = String::from_utf8_lossy(&out.stderr).into_owned();
    let others = sensors.iter().copied().zip(sensor_nodes);
    for (name, guard) in others.chain([("policy_node", policy)]) {
        let out = guard.interrupt(Duration::from_secs(10));
        log.push_str(&format!(
            "\n--- {name}:\n{}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    GraphEpisode { log, track, rclpy }
}

/// Whether the probes see one endpoint pair of the loop.
type Seen = Box<dyn Fn(&RosNode, &RosNode) -> bool>;

/// A sensor's output: its writer (seen by the `readers` probe) and policy_node's
/// reader (seen by the `writers` probe; a probe's own endpoints would match each other).
fn sensor_output<M: RosMessage + 'static>(
    readers: &mut RosNode,
    writers: &mut RosNode,
    topic: &str,
) -> Seen {
    let from_sensor = readers.subscriber::<M>(topic, qos::reliable(10)).unwrap();
    let to_policy = writers.publisher::<M>(topic, qos::reliable(10)).unwrap();
    Box::new(move |r, w| {
        from_sensor.publisher_count(r) >= 1 && to_policy.subscription_count(w) >= 1
    })
}

/// At least `count` readers of `topic` (seen by the `writers` probe's writer).
fn read_by<M: RosMessage + 'static>(writers: &mut RosNode, topic: &str, count: usize) -> Seen {
    let probe = writers.publisher::<M>(topic, qos::reliable(10)).unwrap();
    Box::new(move |_, w| probe.subscription_count(w) >= count)
}

/// Waits until two probe participants see every endpoint of the loop before girona_sim
/// starts: a reader of the ground truth in each sensor node and bag_record, each
/// sensor's output with its writer and policy_node's reader (beacon_publisher's fixes
/// and progress), and policy_node's readers of the twist and IMU. Nodes that the probes see have about as long found each
/// other; a blind 0.5 s sleep was not enough on a loaded machine, where a beacon fix
/// published before policy_node matched was lost and the track left the trainer's.
/// On the COLA2 interface policy_node reads navigator/navigation instead, and rclpy
/// and bag_record read it and controller/thruster_setpoints too.
fn wait_for_loop(domain: u16, sensors: &[&str], interface: Interface, timeout: Duration) {
    let mut readers = test_node("lockstep_probe_readers", domain);
    let mut writers = test_node("lockstep_probe_writers", domain);
    let odometry = writers
        .publisher::<Odometry>("ground_truth/odometry", qos::reliable(10))
        .unwrap();
    // policy_node's navigation readers; on COLA2 also rclpy's and bag_record's, on
    // the navigation and the command.
    let navigation: Vec<Seen> = match interface {
        Interface::Native => vec![
            read_by::<TwistStamped>(&mut writers, "dvl/twist", 1),
            read_by::<Imu>(&mut writers, "imu/data", 1),
        ],
        Interface::Cola2 => vec![
            read_by::<NavSts>(&mut writers, "navigator/navigation", 3),
            read_by::<cola2_msgs::Setpoints>(&mut writers, "controller/thruster_setpoints", 2),
        ],
        Interface::Cola2Velocity => vec![
            read_by::<NavSts>(&mut writers, "navigator/navigation", 3),
            read_by::<cola2_msgs::BodyVelocityReq>(&mut writers, "controller/body_velocity_req", 2),
        ],
    };
    let outputs: Vec<Seen> = sensors
        .iter()
        .map(|&s| match s {
            "sonar_publisher" => {
                sensor_output::<LaserScan>(&mut readers, &mut writers, "sonar/scan")
            }
            "beacon_publisher" => {
                let fixes =
                    sensor_output::<PointStamped>(&mut readers, &mut writers, "beacon/relative");
                let progress =
                    sensor_output::<Header>(&mut readers, &mut writers, "beacon/progress");
                Box::new(move |r: &RosNode, w: &RosNode| fixes(r, w) && progress(r, w))
            }
            "camera_publisher" => {
                sensor_output::<Image>(&mut readers, &mut writers, "camera/image_raw")
            }
            other => panic!("lockstep_episode: no probe for the outputs of {other}"),
        })
        .collect();
    let seen = || {
        odometry.subscription_count(&writers) > sensors.len()
            && navigation.iter().all(|n| n(&readers, &writers))
            && outputs.iter().all(|o| o(&readers, &writers))
    };
    assert!(
        wait_for(&writers, timeout, seen),
        "the loop's nodes did not discover each other within {timeout:?}"
    );
    std::thread::sleep(Duration::from_millis(500));
}

/// Asserts the graph's track stays within `tolerance_m` of the in-process `track`
/// (as [`track_errors`] measures it), and says how close it was.
pub fn assert_on_track(
    graph: &BTreeMap<i64, (f64, f64)>,
    track: &[(f64, f64, f64)],
    tolerance_m: f64,
) {
    let (mean, worst, at) = track_errors(graph, track);
    eprintln!(
        "graph vs in-process over {} steps: mean {mean:.3e} m, worst {worst:.3e} m at {at:.1} s",
        track.len()
    );
    assert!(
        worst <= tolerance_m,
        "the graph strayed {worst:.3e} m from the in-process track at {at:.1} s (tolerance {tolerance_m} m)"
    );
}
