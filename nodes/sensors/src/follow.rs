//! What both sensor nodes do around their sensor model: follow the simulator's
//! episodes (a generated maze is new every episode), read the vehicle pose from
//! ground truth, and publish at their own rate on the stamps of the poses they used.

use auv_msgs::auv::EpisodeEvent;
use auv_msgs::nav_msgs::Odometry;
use auv_sim::SimError;
use auv_sim::scenario::Scenario;
use auv_sim::world::World;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The world of the current episode, rebuilt on each RESET exactly as girona_sim
/// builds it (episode k of a simulator started with `seed` is seeded `seed + k`), and
/// the waypoint the vehicle is heading for.
pub struct EpisodeTracker {
    scenario: Scenario,
    seed: u64,
    episode_id: u32,
    world: World,
    target: usize,
}

impl EpisodeTracker {
    pub fn new(scenario: Scenario, seed: u64) -> Result<EpisodeTracker, SimError> {
        let world = World::for_episode(&scenario.spec.world, seed)?.world;
        Ok(EpisodeTracker {
            scenario,
            seed,
            episode_id: 0,
            world,
            target: 0,
        })
    }

    /// Follows the target waypoint (RESET names it, WAYPOINT_REACHED i moves it to
    /// i + 1, the last one stays) and switches worlds when an episode other than the
    /// current one starts; returns whether it switched.
    pub fn on_event(&mut self, event: &EpisodeEvent) -> Result<bool, SimError> {
        let count = self.world.waypoints().len();
        match event.kind {
            EpisodeEvent::RESET => self.target = event.waypoint_index as usize,
            EpisodeEvent::WAYPOINT_REACHED => {
                self.target = (event.waypoint_index as usize + 1).min(count.saturating_sub(1))
            }
            _ => {}
        }
        if event.kind != EpisodeEvent::RESET || event.episode_id == self.episode_id {
            return Ok(false);
        }
        let seed = self.episode_seed(event.episode_id);
        self.world = World::for_episode(&self.scenario.spec.world, seed)?.world;
        self.episode_id = event.episode_id;
        Ok(true)
    }

    pub fn episode_seed(&self, episode_id: u32) -> u64 {
        auv_sim::world::episode_seed(self.seed, episode_id)
    }

    pub fn episode_id(&self) -> u32 {
        self.episode_id
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// Moves the target on when a vehicle at `xy` (world ENU, m) has reached it, by the
    /// simulator's own rule: the WAYPOINT_REACHED event of that pose may arrive after
    /// the pose itself, and a fix of the old target would be taken for the new one.
    pub fn follow_pose(&mut self, xy: [f64; 2]) {
        if let World::Obstacles(field) = &self.world
            && self.target + 1 < field.waypoints_m.len()
            && field.arrived(self.target, xy)
        {
            self.target += 1;
        }
    }

    /// The waypoint the vehicle is heading for (world ENU x-y, m); `None` in a world
    /// without waypoints.
    pub fn target_m(&self) -> Option<[f64; 2]> {
        self.world.waypoints().get(self.target).copied()
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

/// Position (world ENU, m) and attitude (base_link FLU -> world ENU) from ground
/// truth; `None` for a non-finite or zero quaternion.
pub fn pose(odom: &Odometry) -> Option<(Vector3<f64>, UnitQuaternion<f64>)> {
    let p = &odom.pose.pose.position;
    let q = &odom.pose.pose.orientation;
    let position = Vector3::new(p.x, p.y, p.z);
    let raw = Quaternion::new(q.w, q.x, q.y, q.z);
    let ok = position
        .iter()
        .chain(raw.coords.iter())
        .all(|v| v.is_finite())
        && raw.norm() > 1e-6;
    ok.then(|| (position, UnitQuaternion::from_quaternion(raw)))
}

/// A ground-truth message's stamp (ns) and pose if the gate lets it through; a NaN or
/// zero pose is skipped with a warning naming `what` would have been made from it.
pub fn due_pose(
    gate: &mut RateGate,
    odom: &Odometry,
    what: &str,
) -> Option<(u64, Vector3<f64>, UnitQuaternion<f64>)> {
    let stamp_ns = odom.header.stamp.to_nanos().max(0) as u64;
    if !gate.due(stamp_ns) {
        return None;
    }
    let Some((position, attitude)) = pose(odom) else {
        log::warn!(
            "ground truth with a NaN or zero pose at {:?}: no {what}",
            odom.header.stamp
        );
        return None;
    };
    Some((stamp_ns, position, attitude))
}

/// Lets through one stamp per period: stamps at `period` spacing pass, and a stamp
/// that goes backwards (a new simulator run) restarts the gate.
#[derive(Debug, Clone)]
pub struct RateGate {
    period_ns: u64,
    last_ns: Option<u64>,
}

impl RateGate {
    pub fn new(rate_hz: f64) -> RateGate {
        RateGate {
            period_ns: (1e9 / rate_hz).round() as u64,
            last_ns: None,
        }
    }

    pub fn due(&mut self, stamp_ns: u64) -> bool {
        let due = match self.last_ns {
            None => true,
            // 1 ms of slack: stamps from a 10 Hz simulator pass a 10 Hz gate every time.
            Some(last) => stamp_ns < last || stamp_ns + 1_000_000 >= last + self.period_ns,
        };
        if due {
            self.last_ns = Some(stamp_ns);
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_passes_one_stamp_per_period() {
        let mut gate = RateGate::new(5.0);
        let passed: Vec<u64> = (0..20u64)
            .map(|k| k * 100_000_000)
            .filter(|&t| gate.due(t))
            .collect();
        assert_eq!(
            passed,
            (0..10u64).map(|k| k * 200_000_000).collect::<Vec<_>>()
        );
        let mut same = RateGate::new(10.0);
        assert!((0..10u64).all(|k| same.due(k * 100_000_000)));
        assert!(same.due(0), "a restarted simulator restarts the gate");
    }

    #[test]
    fn the_target_moves_on_at_the_pose_that_reaches_it() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/maze_simple.yaml"
        );
        let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
        let mut t = EpisodeTracker::new(scenario, 1).unwrap();
        let w = t.world().waypoints().to_vec();
        assert_eq!(t.target_m(), Some(w[0]));
        t.follow_pose([w[0][0] - 2.0, w[0][1]]);
        assert_eq!(
            t.target_m(),
            Some(w[0]),
            "2 m short of a 1.5 m arrival radius"
        );
        t.follow_pose([w[0][0] - 1.0, w[0][1]]);
        assert_eq!(t.target_m(), Some(w[1]));
        // The simulator's event for the same pose changes nothing more.
        let reached = EpisodeEvent {
            kind: EpisodeEvent::WAYPOINT_REACHED,
            waypoint_index: 0,
            ..Default::default()
        };
        t.on_event(&reached).unwrap();
        assert_eq!(t.target_m(), Some(w[1]));
        t.follow_pose(w[2]);
        t.follow_pose(w[1]);
        t.follow_pose(w[2]);
        assert_eq!(t.target_m(), Some(w[2]), "the last one stays");
        t.follow_pose(w[2]);
        assert_eq!(t.target_m(), Some(w[2]));
    }

    #[test]
    fn bad_quaternions_are_refused() {
        let mut odom = Odometry::default();
        odom.pose.pose.orientation.w = 0.0;
        assert!(pose(&odom).is_none(), "all-zero quaternion");
        odom.pose.pose.orientation.w = 1.0;
        assert!(pose(&odom).is_some());
        odom.pose.pose.position.x = f64::NAN;
        assert!(pose(&odom).is_none());
    }
}
