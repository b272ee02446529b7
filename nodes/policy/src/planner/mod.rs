//! The onboard planner: where to steer, from the vehicle's own sensors alone. It
//! dead-reckons its pose from the DVL and IMU (`auv_geometry::reckoning`), locates the waypoint
//! from the beacon's fixes ([`beacon_goal`]), maps the sonar's echoes ([`echo_map`])
//! and steers down the shortest path that keeps clear of them (a distance field of the
//! goal, `auv_geometry::geodesic`). No absolute position and no map enter. A beacon model
//! with the planner input gets its heading error each step; the trainer's reference
//! pilot flies it directly. Deterministic, so policy_node and the trainer agree on
//! every step.

pub mod beacon_goal;
pub mod echo_map;

use crate::contract::PlannerMeta;
use crate::encoder::{EncodeError, Motion, finite};
use auv_geometry::geodesic::DistanceField;
use auv_geometry::reckoning::{DeadReckoning, Pose, Sample};
use auv_geometry::{Obstacle, ObstacleIndex};
use beacon_goal::BeaconGoal;
use echo_map::{EchoMap, apart};
use std::f64::consts::{PI, TAU};

/// Clearance the path keeps from obstacles, m: a metre closer costs as much as going
/// round (see [`DistanceField`]); 2.5 m measured best of 1.5 to 4 (the map pilot on
/// the held-out generated mazes).
pub const CLEARANCE_M: f64 = 2.5;

/// Cell of the distance grid, m: the hull's half-width.
pub const CELL_M: f64 = 0.5;

/// How far down the path the planner aims, m.
const LOOKAHEAD_M: f64 = 2.0;

/// Step of the walk down the field towards the aim point, m, and the directions
/// tried at each step.
const WALK_M: f64 = 0.25;
const WALK_DIRECTIONS: usize = 32;

/// The field is rebuilt at most this often (steps) while new echoes come in or the
/// goal moves.
const REBUILD_STEPS: u32 = 5;

/// The field is rebuilt when the goal has moved this far from the one it was built
/// for, m, and it covers this much round the vehicle and the goal (nothing tells the
/// planner how big the maze is), m.
const GOAL_SHIFT_M: f64 = 0.5;
const MARGIN_M: f64 = 30.0;

/// The field of `goal_m` among `obstacles`, over a grid holding them and `cover_m`;
/// None without obstacles that make an index.
pub fn field(
    obstacles: Vec<Obstacle>,
    goal_m: [f64; 2],
    cover_m: &[[f64; 2]],
) -> Option<DistanceField> {
    let index = ObstacleIndex::new(obstacles).ok()?;
    Some(DistanceField::new(
        &index,
        goal_m,
        cover_m,
        CLEARANCE_M,
        CELL_M,
    ))
}

/// The bearing of the aim point from the vehicle's heading at `pose`, rad (to port
/// positive, in [-pi, pi)): walk `LOOKAHEAD_M` down `field`; where the walk ends is
/// the aim.
pub fn aim_error(field: &mut DistanceField, pose: Pose) -> f64 {
    let mut at = pose.at_m;
    for _ in 0..(LOOKAHEAD_M / WALK_M).ceil() as usize {
        let from = at;
        // The first of the nearest.
        let mut best: Option<(f64, [f64; 2])> = None;
        for i in 0..WALK_DIRECTIONS {
            let a = i as f64 * TAU / WALK_DIRECTIONS as f64;
            let p = [from[0] + WALK_M * a.cos(), from[1] + WALK_M * a.sin()];
            let d = field.distance_m(p);
            if best.is_none_or(|(b, _)| d.total_cmp(&b).is_lt()) {
                best = Some((d, p));
            }
        }
        at = best.map_or(from, |(_, p)| p);
    }
    let aim = (at[1] - pose.at_m[1]).atan2(at[0] - pose.at_m[0]);
    (aim - pose.heading_rad + PI).rem_euclid(TAU) - PI
}

/// The route to a goal among the echoes heard: the echo map and the distance field
/// over it, rebuilt as echoes come in and the goal moves.
#[derive(Debug, Clone)]
pub struct EchoRoute {
    map: EchoMap,
    field: Option<DistanceField>,
    /// The goal the field was built for, m.
    field_goal: Option<[f64; 2]>,
    /// Steps since the field was last rebuilt, and whether anything changed since.
    since_rebuild: u32,
    stale: bool,
}

impl EchoRoute {
    pub fn new(meta: &PlannerMeta) -> EchoRoute {
        EchoRoute {
            map: EchoMap::new(meta),
            field: None,
            field_goal: None,
            since_rebuild: 0,
            stale: false,
        }
    }

    /// Forgets the echoes and the route (a new episode).
    pub fn reset(&mut self) {
        self.map.clear();
        self.retarget();
    }

    /// Drops the route (a new goal is tracked; the echoes stay known).
    pub fn retarget(&mut self) {
        self.field = None;
        self.field_goal = None;
        self.since_rebuild = 0;
        self.stale = false;
    }

    /// One step at `pose` with this scan, towards `goal` (m, in the pose's frame);
    /// returns the heading error to steer by ([`aim_error`]), None while there is no
    /// goal.
    pub fn step(&mut self, pose: Pose, ranges: &[f32], goal: Option<[f64; 2]>) -> Option<f64> {
        let moved = match (goal, self.field_goal) {
            (Some(g), Some(f)) => apart(g, f) > GOAL_SHIFT_M,
            (Some(_), None) => true,
            _ => false,
        };
        self.stale |= moved;
        if self.field.is_none() && moved {
            self.rebuild(pose, goal);
        }
        self.stale |= self.map.look(pose, ranges);
        self.since_rebuild += 1;
        if self.stale && self.since_rebuild >= REBUILD_STEPS {
            self.rebuild(pose, goal);
        }
        Some(aim_error(self.field.as_mut()?, pose))
    }

    fn rebuild(&mut self, pose: Pose, goal: Option<[f64; 2]>) {
        self.since_rebuild = 0;
        self.stale = false;
        self.field_goal = goal;
        self.field = goal.and_then(|g| {
            let here = pose.at_m;
            let lo = [here[0].min(g[0]) - MARGIN_M, here[1].min(g[1]) - MARGIN_M];
            let hi = [here[0].max(g[0]) + MARGIN_M, here[1].max(g[1]) + MARGIN_M];
            field(self.map.obstacles(), g, &[lo, hi])
        });
    }
}

/// The planner of one episode, fed each control step.
#[derive(Debug, Clone)]
pub struct Planner {
    reckoning: DeadReckoning,
    /// The pose reckoned at the last step.
    pose: Option<Pose>,
    goal: BeaconGoal,
    /// The fix added last: a step that holds on to it (a dropout) adds it only once.
    last_fix: Option<[f64; 2]>,
    route: EchoRoute,
}

impl Planner {
    pub fn new(meta: &PlannerMeta) -> Planner {
        Planner {
            reckoning: DeadReckoning::default(),
            pose: None,
            goal: BeaconGoal::new(meta.beacon_range_std_m, meta.beacon_bearing_std_deg),
            last_fix: None,
            route: EchoRoute::new(meta),
        }
    }

    /// A new episode: the reckoning starts again where the next step is, nothing is
    /// known.
    pub fn reset(&mut self) {
        self.reckoning.reset();
        self.pose = None;
        self.retarget();
        self.route.reset();
    }

    /// A new waypoint is tracked: its pinger's fixes start again.
    pub fn retarget(&mut self) {
        self.goal.reset();
        self.last_fix = None;
        self.route.retarget();
    }

    /// The pose reckoned at the last step (origin where the episode started).
    pub fn pose(&self) -> Option<Pose> {
        self.pose
    }

    /// Where the fixes so far put the waypoint, in the reckoning's frame, m.
    pub fn goal_m(&self) -> Option<[f64; 2]> {
        self.goal.estimate_m()
    }

    /// One control step stamped `time_ns` (after the last): the motion of that stamp,
    /// the scan (one range per beam, m) and the beacon fix in use (body FLU x-y, m,
    /// taken at the last step's pose: the receiver's rate is the control rate; the
    /// same fix held over a dropout counts once). Returns the heading error to steer by, rad (to
    /// port positive), None until a fix has located the waypoint. Motion that is not
    /// finite is refused and changes nothing.
    pub fn step(
        &mut self,
        time_ns: u64,
        motion: &Motion,
        ranges: &[f32],
        fix: Option<[f64; 2]>,
    ) -> Result<Option<f64>, EncodeError> {
        finite("surge velocity", motion.surge_m_s)?;
        finite("sway velocity", motion.sway_m_s)?;
        finite("heading", motion.heading_rad)?;
        let sample = Sample {
            surge_m_s: motion.surge_m_s,
            sway_m_s: motion.sway_m_s,
            heading_rad: motion.heading_rad,
        };
        let pose = self.reckoning.advance(time_ns, sample);
        let taken_at = self.pose.replace(pose).unwrap_or(pose);
        if let Some(fix) = fix.filter(|f| f.iter().all(|v| v.is_finite()))
            && self.last_fix != Some(fix)
        {
            self.goal.add(taken_at, fix);
            self.last_fix = Some(fix);
        }
        Ok(self.route.step(pose, ranges, self.goal.estimate_m()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta() -> PlannerMeta {
        PlannerMeta {
            sonar_mount_flu_m: [0.0, 0.0],
            beam_bearings_deg: vec![-30.0, 0.0, 30.0],
            echo_max_m: 10.0,
            beacon_range_std_m: 0.1,
            beacon_bearing_std_deg: 1.0,
        }
    }

    fn still(heading_rad: f64) -> Motion {
        Motion {
            heading_rad,
            ..Motion::default()
        }
    }

    #[test]
    fn the_planner_steers_at_the_pinger_and_round_an_echo_in_the_way() {
        let mut p = Planner::new(&meta());
        let open = [10.0f32; 3];
        // No fix yet: nothing to steer by.
        assert_eq!(p.step(0, &still(0.0), &open, None).unwrap(), None);
        // The pinger 20 m ahead and 20 m to port: 45 deg to port.
        let e = p.step(100_000_000, &still(0.0), &open, Some([20.0, 20.0]));
        let e = e.unwrap().unwrap();
        assert!((e - PI / 4.0).abs() < 0.1, "{e}");
        // Heading straight at a pinger 20 m ahead with a wall 4 m ahead: the route
        // turns off the straight line once the field is rebuilt.
        p.reset();
        p.step(0, &still(0.0), &open, Some([20.0, 0.0])).unwrap();
        let mut e = 0.0;
        for k in 1..=REBUILD_STEPS as u64 {
            let wall = [
                4.0f32 / 30f32.to_radians().cos(),
                4.0,
                4.0 / 30f32.to_radians().cos(),
            ];
            e = p
                .step(k * 100_000_000, &still(0.0), &wall, None)
                .unwrap()
                .unwrap();
        }
        assert!(e.abs() > 0.3, "still heading into the wall: {e}");
        // Motion that is not finite is refused.
        let bad = Motion {
            surge_m_s: f64::NAN,
            ..Motion::default()
        };
        assert!(p.step(10_000_000_000, &bad, &open, None).is_err());
    }

    #[test]
    fn a_fix_held_over_a_dropout_counts_once() {
        let mut p = Planner::new(&meta());
        let open = [10.0f32; 3];
        let ahead = Motion {
            surge_m_s: 1.0,
            ..Motion::default()
        };
        p.step(0, &ahead, &open, None).unwrap();
        // Taken at the origin: the pinger 20 m east.
        p.step(100_000_000, &ahead, &open, Some([20.0, 0.0]))
            .unwrap();
        // A dropout: the same fix is still the one in use. Placed again from 0.1 m on
        // it would pull the estimate east.
        p.step(200_000_000, &ahead, &open, Some([20.0, 0.0]))
            .unwrap();
        assert_eq!(p.goal_m(), Some([20.0, 0.0]));
        // A new fix counts, placed from the pose of the step before (0.2 m on): 19.2.
        p.step(300_000_000, &ahead, &open, Some([19.0, 0.0]))
            .unwrap();
        let [x, _] = p.goal_m().unwrap();
        assert!(x > 19.3 && x < 19.9, "{x}");
    }
}
