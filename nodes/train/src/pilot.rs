//! The map pilot: a reference controller for the obstacle task that reads the map the
//! vehicle never has (the simulator's obstacles) and steers down the shortest free
//! path to the current waypoint. It says how hard a scenario is for this vehicle and
//! its dynamics, apart from what a policy can see: `ppo_train eval --map-pilot` flies
//! it on the same held-out episodes as a model. With a sight limit it knows only the
//! obstacles that came that close, or that the sonar has echoed from: what a vehicle
//! that remembers everything its sensors ever showed it could do at best. Onboard it
//! also takes its pose and waypoints from its own sensors ([`crate::onboard`]).

use crate::env::ObstacleEnv;
use crate::onboard::{BeaconGoal, DeadReckoning, Pose};
use auv_policy::contract::ActionMeta;
use auv_sensors::sonar::Sonar;
use auv_sim::geodesic::DistanceField;
use auv_sim::geometry::{Obstacle, ObstacleIndex, distance};
use auv_sim::world::World;
use auv_sim::{Simulator, frames};
use std::f64::consts::{PI, TAU};

/// Clearance the pilot's path keeps from obstacles, m: a metre closer costs as much
/// as going round (see [`DistanceField`]); 2.5 m measured best of 1.5 to 4.
const CLEARANCE_M: f64 = 2.5;

/// Cell of the distance grid, m: the hull's half-width.
const CELL_M: f64 = 0.5;

/// How far down the path the pilot aims, m.
const LOOKAHEAD_M: f64 = 2.0;

/// Step of the walk down the field towards the aim point, m, and the directions
/// tried at each step.
const WALK_M: f64 = 0.25;
const WALK_DIRECTIONS: usize = 32;

/// Surge action when heading straight at the aim point (about 0.9 m/s); less as the
/// heading error grows, none from 1 rad. On the 100 held-out generated mazes 0.3
/// timed out in pockets (63 % success), 0.6 did best (94 %), 1.0 collided more (89 %).
const SURGE: f64 = 0.6;

/// Yaw action per rad of heading error, and per rad/s of yaw rate (damping): nearly
/// bang-bang, since the hull turns slowly (at most about 0.5 rad/s); gains of 2 and 1
/// left it 5 points lower.
const YAW_GAIN: f64 = 8.0;
const YAW_RATE_GAIN: f64 = 2.0;

/// The pilot's actions and their thruster mapping: surge on both horizontal
/// thrusters, yaw as their difference.
pub fn action_meta() -> ActionMeta {
    ActionMeta {
        names: vec!["surge".into(), "yaw".into()],
        thrusters: vec![
            vec![1.0, -1.0],
            vec![1.0, 1.0],
            vec![0.0, 0.0],
            vec![0.0, 0.0],
            vec![0.0, 0.0],
        ],
    }
}

/// What the pilot knows of the obstacles, and of where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sight {
    /// Every obstacle, from the start.
    Map,
    /// Those that came within this distance of the vehicle, m (in any direction:
    /// more than a 5-beam sonar sees); remembered.
    Within(f64),
    /// Those a sonar beam has echoed from, whole; remembered (the vehicle's own
    /// sonar, but one echo shows all of an obstacle).
    Sonar,
    /// Only the points the sonar's echoes came from, remembered, and the surfaces a
    /// beam swept between them ([`SWEEP_LINK_M`]): an occupancy map of the echoes (at
    /// the true pose, so without the drift dead reckoning would add).
    Echoes,
    /// The echo points placed at the dead-reckoned pose, and the waypoint located
    /// from the beacon's fixes (see [`crate::onboard`]): nothing from the simulator but
    /// what the vehicle's own sensors give, so what an onboard planner could do.
    Onboard,
}

impl Sight {
    /// Whether the pilot needs the beacon receiver in its environment.
    pub fn needs_beacon(self) -> bool {
        self == Sight::Onboard
    }
}

/// Radius of the obstacle an echo point stands for, m, and how far apart the kept
/// echo points are at least, m.
const ECHO_RADIUS_M: f64 = 0.25;
const ECHO_SPACING_M: f64 = 0.5;

/// With [`Sight::Echoes`] and [`Sight::Onboard`], the field is rebuilt at most this
/// often (control steps) while new echo points come in (or the waypoint's estimate
/// moves).
const ECHO_REBUILD_STEPS: u32 = 5;

/// Two echoes of one beam on consecutive steps this close are taken for one surface
/// swept, and the segment between them as an obstacle, m: a thin pipe met at a shallow
/// angle gives echoes metres apart along it, and the gaps between them let the path
/// through. On three validation hundreds of generated mazes (not the held-out ones)
/// the onboard pilot finished 88, 90 and 86 % with 3 m against 83, 90 and 82 %
/// without; 1.5 m gave 86 and 89 %. Joining any two echoes within 3 m (not only a
/// beam's sweep) also walls off passable gaps: 9 % timeouts on one hundred.
const SWEEP_LINK_M: f64 = 3.0;

/// An obstacle is echoed from if an echo point lies this close to it, m: the range
/// noise and the beam's cone (3 deg, 0.26 m across at 10 m).
const ECHO_TOLERANCE_M: f64 = 0.3;

/// [`Sight::Onboard`]: the field is rebuilt when the waypoint's estimate has moved
/// this far from the goal it was built for, m, and it covers this much round the
/// vehicle and the goal (nothing tells it how big the maze is), m.
const GOAL_SHIFT_M: f64 = 0.5;
const ONBOARD_MARGIN_M: f64 = 30.0;

/// The pilot of one episode: what it knows of the map, and the distance field of its
/// current waypoint over that.
pub struct MapPilot {
    sight: Sight,
    /// The vehicle's sonar, whose echoes [`Sight::Sonar`] and [`Sight::Echoes`] learn
    /// from.
    sonar: Sonar,
    /// Which of the world's obstacles the pilot knows.
    known: Vec<bool>,
    /// The echo points kept, x-y in the pilot's frame, m ([`Sight::Echoes`],
    /// [`Sight::Onboard`]).
    echoes: Vec<[f64; 2]>,
    /// Steps since the field was last rebuilt, and whether echo points came since.
    since_rebuild: u32,
    stale: bool,
    field: Option<DistanceField>,
    /// The goal the field was built for, in the pilot's frame, m.
    field_goal: Option<[f64; 2]>,
    /// [`Sight::Onboard`]: the reckoning, its pose at this step, and the waypoint's
    /// estimate.
    reckoning: DeadReckoning,
    pose: Option<Pose>,
    goal: BeaconGoal,
    /// Where the episode started, m: only to measure the reckoning's error.
    start_m: [f64; 2],
    /// Segments joining the echoes one beam gave on consecutive steps, m: the
    /// surface the beam swept ([`SWEEP_LINK_M`]).
    links: Vec<([f64; 2], [f64; 2])>,
    /// Each beam's echo point of the last step, if it had one.
    sweeps: Vec<Option<[f64; 2]>>,
}

impl MapPilot {
    /// A pilot that knows what `sight` says, in this environment (its sonar, and its
    /// beacon receiver's errors).
    pub fn new(sight: Sight, env: &ObstacleEnv) -> MapPilot {
        let beacon = env.beacon_config().cloned().unwrap_or_default();
        MapPilot {
            sight,
            sonar: env.sonar().clone(),
            known: Vec::new(),
            echoes: Vec::new(),
            since_rebuild: 0,
            stale: false,
            field: None,
            field_goal: None,
            reckoning: DeadReckoning::default(),
            pose: None,
            goal: BeaconGoal::new(beacon.range_noise_std_m, beacon.bearing_noise_std_deg),
            start_m: [0.0; 2],
            links: Vec::new(),
            sweeps: Vec::new(),
        }
    }

    /// Starts an episode: with a sight limit nothing is known yet.
    pub fn reset(&mut self, env: &ObstacleEnv) {
        self.known.clear();
        self.echoes.clear();
        self.links.clear();
        self.sweeps.clear();
        self.reckoning.reset();
        self.pose = None;
        let p = env.simulator().position_enu();
        self.start_m = [p.x, p.y];
        self.retarget(env);
    }

    /// A new waypoint is tracked (an episode's start, or one reached).
    pub fn retarget(&mut self, env: &ObstacleEnv) {
        self.goal.reset();
        self.rebuild(env);
    }

    /// Where the pilot thinks the vehicle is: the dead-reckoned pose onboard (once
    /// reckoned), else the simulator's.
    fn where_am_i(&self, sim: &Simulator) -> Pose {
        self.pose.unwrap_or_else(|| {
            let p = sim.position_enu();
            Pose {
                at_m: [p.x, p.y],
                heading_rad: frames::yaw_of(&sim.attitude_enu()),
            }
        })
    }

    /// Builds the field of the current goal over the known obstacles (after each
    /// retarget, and whenever something new is known).
    fn rebuild(&mut self, env: &ObstacleEnv) {
        let sim = env.simulator();
        let World::Obstacles(o) = sim.world() else {
            self.field = None;
            return;
        };
        let all = o.index.obstacles();
        self.known.resize(all.len(), self.sight == Sight::Map);
        let known: Vec<Obstacle> = match self.sight {
            Sight::Echoes | Sight::Onboard => (self.echoes.iter())
                .map(|e| Obstacle::circle(e[0], e[1], ECHO_RADIUS_M))
                .chain(
                    self.links
                        .iter()
                        .map(|l| Obstacle::Segment { a_m: l.0, b_m: l.1 }),
                )
                .collect(),
            _ => (all.iter().zip(&self.known))
                .filter(|(_, k)| **k)
                .map(|(ob, _)| ob.clone())
                .collect(),
        };
        self.since_rebuild = 0;
        self.stale = false;
        let (goal, cover) = match self.sight {
            Sight::Onboard => {
                let here = self.where_am_i(sim).at_m;
                let goal = self.goal.estimate_m();
                let cover = goal.map(|g| {
                    let lo = [here[0].min(g[0]), here[1].min(g[1])];
                    let hi = [here[0].max(g[0]), here[1].max(g[1])];
                    let m = ONBOARD_MARGIN_M;
                    [[lo[0] - m, lo[1] - m], [hi[0] + m, hi[1] + m]]
                });
                (goal, cover)
            }
            _ => {
                let area = o.index.bounds();
                let goal = o.waypoints_m.get(sim.episode().target).copied();
                (goal, Some([area.min_m, area.max_m]))
            }
        };
        self.field_goal = goal;
        self.field = match (goal, cover, ObstacleIndex::new(known)) {
            (Some(w), Some(cover), Ok(index)) => {
                Some(DistanceField::new(&index, w, &cover, CLEARANCE_M, CELL_M))
            }
            _ => None,
        };
    }

    /// Onboard, reckons this step's pose and takes the beacon fix in use (taken at
    /// the last step's pose).
    fn reckon(&mut self, env: &ObstacleEnv) {
        if self.sight != Sight::Onboard {
            return;
        }
        let pose = self
            .reckoning
            .advance(env.simulator().time_ns(), env.motion());
        let taken_at = self.pose.replace(pose).unwrap_or(pose);
        if let Some(fix) = env.beacon_in_use() {
            self.goal.add(taken_at, fix);
        }
        let moved = match (self.goal.estimate_m(), self.field_goal) {
            (Some(g), Some(f)) => apart(g, f) > GOAL_SHIFT_M,
            (Some(_), None) => true,
            _ => false,
        };
        self.stale |= moved;
        if self.field.is_none() && moved {
            self.rebuild(env);
        }
    }

    /// Learns what is now in sight (the sonar's current scan); rebuilds the field if
    /// there is anything new.
    fn look(&mut self, env: &ObstacleEnv) {
        let sim = env.simulator();
        let World::Obstacles(o) = sim.world() else {
            return;
        };
        let pose = self.where_am_i(sim);
        let [x, y] = pose.at_m;
        let echoes: Vec<(usize, [f64; 2])> = match self.sight {
            Sight::Map => return,
            Sight::Within(_) => Vec::new(),
            Sight::Sonar | Sight::Echoes | Sight::Onboard => (self.sonar)
                .echo_points(x, y, pose.heading_rad, env.ranges())
                .collect(),
        };
        if matches!(self.sight, Sight::Echoes | Sight::Onboard) {
            self.sweeps.resize(self.sonar.beam_count(), None);
            let mut last = vec![None; self.sweeps.len()];
            for (beam, e) in echoes {
                if let Some(prev) = self.sweeps[beam]
                    && apart(prev, e) < SWEEP_LINK_M
                    && prev != e
                {
                    self.links.push((prev, e));
                    self.stale = true;
                }
                last[beam] = Some(e);
                if self.echoes.iter().all(|k| apart(*k, e) >= ECHO_SPACING_M) {
                    self.echoes.push(e);
                    self.stale = true;
                }
            }
            self.sweeps = last;
            self.since_rebuild += 1;
            if self.stale && self.since_rebuild >= ECHO_REBUILD_STEPS {
                self.rebuild(env);
            }
            return;
        }
        let seen = |ob: &Obstacle| match self.sight {
            Sight::Within(m) => distance(ob, [x, y]) <= m,
            _ => echoes.iter().any(|e| distance(ob, e.1) <= ECHO_TOLERANCE_M),
        };
        let mut new = false;
        for (k, ob) in self.known.iter_mut().zip(o.index.obstacles()) {
            if !*k && seen(ob) {
                *k = true;
                new = true;
            }
        }
        if new {
            self.rebuild(env);
        }
    }

    /// The bearing of the pilot's aim point from the vehicle's heading, rad (ENU,
    /// to port positive), at the environment's current step: walk `LOOKAHEAD_M` down
    /// the field; where the walk ends is the aim. None without a goal.
    pub fn heading_error(&mut self, env: &ObstacleEnv) -> Option<f64> {
        self.reckon(env);
        self.look(env);
        let field = self.field.as_ref()?;
        let pose = self.where_am_i(env.simulator());
        let mut at = pose.at_m;
        for _ in 0..(LOOKAHEAD_M / WALK_M).ceil() as usize {
            let from = at;
            at = (0..WALK_DIRECTIONS)
                .map(|i| {
                    let a = i as f64 * TAU / WALK_DIRECTIONS as f64;
                    [from[0] + WALK_M * a.cos(), from[1] + WALK_M * a.sin()]
                })
                .min_by(|a, b| field.distance_m(*a).total_cmp(&field.distance_m(*b)))
                .unwrap_or(from);
        }
        let aim = (at[1] - pose.at_m[1]).atan2(at[0] - pose.at_m[0]);
        Some((aim - pose.heading_rad + PI).rem_euclid(TAU) - PI)
    }

    /// The [surge, yaw] action at the environment's current step (see
    /// [`action_meta`]): turn towards the aim point of [`MapPilot::heading_error`],
    /// slower the further off it is.
    pub fn action(&mut self, env: &ObstacleEnv) -> Option<[f32; 2]> {
        let error = self.heading_error(env)?;
        let yaw_rate = env.motion().yaw_rate_rad_s;
        let turn = (YAW_GAIN * error - YAW_RATE_GAIN * yaw_rate).clamp(-1.0, 1.0);
        let surge = SURGE * (1.0 - error.abs().min(1.0));
        Some([surge as f32, turn as f32])
    }

    /// Onboard, how far the dead-reckoned position is from the true one, m (the pose
    /// is only reckoned onboard).
    pub fn reckoning_error_m(&self, sim: &Simulator) -> Option<f64> {
        let pose = self.pose?;
        let p = sim.position_enu();
        let at = [
            pose.at_m[0] + self.start_m[0],
            pose.at_m[1] + self.start_m[1],
        ];
        Some(apart(at, [p.x, p.y]))
    }
}

/// The distance between two points, m.
fn apart(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
