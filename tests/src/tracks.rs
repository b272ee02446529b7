//! Vehicle tracks: one lockstep episode flown over DDS with the odometry it recorded,
//! and how far it strays from the track the trainer's in-process evaluation flies for
//! the same seed.

use crate::harness::{describe, fresh_domain, record_odometry, require_private_netns, spawn_node};
use auv_bag::BagReader;
use auv_msgs::RosMessage;
use auv_msgs::cdr;
use auv_msgs::nav_msgs::Odometry;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

/// Odometry positions of a bag by stamp: ns -> (x, y), m.
pub fn odometry_track(bag: &Path) -> BTreeMap<i64, (f64, f64)> {
    let mut track = BTreeMap::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if m.type_name() == Odometry::TYPE_NAME {
                let o = cdr::decode::<Odometry>(m.data).unwrap();
                let p = o.pose.pose.position;
                track.insert(o.header.stamp.to_nanos(), (p.x, p.y));
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    track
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

/// What one lockstep episode over DDS left: girona_sim's log and the recorded track.
pub struct GraphEpisode {
    pub log: String,
    pub track: BTreeMap<i64, (f64, f64)>,
}

impl GraphEpisode {
    /// How many episode events of `kind` (as girona_sim logs them: `Done`,
    /// `WaypointReached`, ...) the episode had.
    pub fn count(&self, kind: &str) -> usize {
        self.log.matches(&format!(": {kind} (")).count()
    }
}

/// Flies one lockstep episode of `scenario` seeded `seed` in the private namespace:
/// the `sensors` nodes (given the same scenario and seed) and policy_node with
/// `model` (waiting for the twist and IMU of each observation as long as girona_sim
/// waits for it) start first, then bag_record on the odometry and girona_sim, which
/// must finish within `timeout`.
pub fn lockstep_episode(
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
    let _sensors: Vec<_> = sensors.iter().map(|s| node(s, &world)).collect();
    let _policy = node(
        "policy_node",
        &[
            format!("model:={}", model.display()),
            "sync_wait_s:=2.0".into(),
        ],
    );
    let bag = std::env::temp_dir().join(format!("auv_lockstep_{}_{}", std::process::id(), domain));
    let _ = std::fs::remove_dir_all(&bag);
    let recorder = record_odometry(domain, &bag);
    std::thread::sleep(Duration::from_millis(500));
    let mut sim_params = world.to_vec();
    sim_params.extend(["mode:=lockstep".into(), "max_episodes:=1".into()]);
    let out = node("girona_sim", &sim_params).wait(timeout);
    assert!(out.status.success(), "{}", describe("girona_sim", &out));
    let recorded = recorder.interrupt(Duration::from_secs(20));
    assert!(
        recorded.status.success(),
        "{}",
        describe("bag_record", &recorded)
    );
    let track = odometry_track(&bag);
    let _ = std::fs::remove_dir_all(&bag);
    GraphEpisode {
        log: String::from_utf8_lossy(&out.stderr).into_owned(),
        track,
    }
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
