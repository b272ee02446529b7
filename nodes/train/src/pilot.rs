//! The map pilot: a reference controller for the obstacle task that reads the map the
//! vehicle never has (the simulator's obstacles) and steers down the shortest free
//! path to the current waypoint. It says how hard a scenario is for this vehicle and
//! its dynamics, apart from what a policy can see: `ppo_train eval --map-pilot` flies
//! it on the same held-out episodes as a model. With a sight limit it knows only the
//! obstacles that came that close, or that the sonar has echoed from: what a vehicle
//! that remembers everything its sensors ever showed it could do at best. Onboard it
//! also takes its pose and waypoints from its own sensors: it flies the onboard
//! planner ([`auv_policy::planner`]) a beacon model with the planner input gets its
//! heading from.

use crate::env::{ObstacleEnv, planner_meta};
use auv_geometry::reckoning::Pose;
use auv_policy::contract::ActionMeta;
use auv_policy::planner::echo_map::EchoMap;
use auv_policy::planner::{self, EchoRoute, Planner};
use auv_sim::geodesic::DistanceField;
use auv_sim::geometry::{Obstacle, distance};
use auv_sim::world::World;
use auv_sim::{Simulator, frames};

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
    /// beam swept between them: the onboard planner's echo map
    /// ([`auv_policy::planner::echo_map`]), but at the true pose and towards the
    /// true waypoint (so without the drift dead reckoning would add).
    Echoes,
    /// The onboard planner ([`auv_policy::planner`]): the echo points placed at the
    /// dead-reckoned pose, and the waypoint located from the beacon's fixes; nothing
    /// from the simulator but what the vehicle's own sensors give.
    Onboard,
}

impl Sight {
    /// Whether the pilot needs the beacon receiver in its environment.
    pub fn needs_beacon(self) -> bool {
        self == Sight::Onboard
    }
}

/// An obstacle is echoed from if an echo point lies this close to it, m: the range
/// noise and the beam's cone (3 deg, 0.26 m across at 10 m).
const ECHO_TOLERANCE_M: f64 = 0.3;

/// The pilot of one episode: what it knows of the map, and how it finds its way.
pub struct MapPilot {
    sight: Sight,
    /// Where the sonar's echoes come from ([`Sight::Sonar`]).
    echo_map: EchoMap,
    /// Which of the world's obstacles the pilot knows, and the field of its current
    /// waypoint over them ([`Sight::Map`], [`Sight::Within`], [`Sight::Sonar`]).
    known: Vec<bool>,
    field: Option<DistanceField>,
    /// [`Sight::Echoes`]: the route among the echoes, at the true pose.
    route: EchoRoute,
    /// [`Sight::Onboard`]: the onboard planner.
    planner: Planner,
    /// Where the episode started: only to measure the reckoning's error.
    start: ReckoningCheck,
}

impl MapPilot {
    /// A pilot that knows what `sight` says, in this environment (its sonar, and its
    /// beacon receiver's errors).
    pub fn new(sight: Sight, env: &ObstacleEnv) -> MapPilot {
        let beacon = env.beacon_config().cloned().unwrap_or_default();
        let meta = planner_meta(env.sonar().config(), &beacon);
        MapPilot {
            sight,
            echo_map: EchoMap::new(&meta),
            known: Vec::new(),
            field: None,
            route: EchoRoute::new(&meta),
            planner: Planner::new(&meta),
            start: ReckoningCheck::default(),
        }
    }

    /// Starts an episode: with a sight limit nothing is known yet.
    pub fn reset(&mut self, env: &ObstacleEnv) {
        self.known.clear();
        self.route.reset();
        self.planner.reset();
        self.start = ReckoningCheck::at_start(env.simulator());
        self.retarget(env);
    }

    /// A new waypoint is tracked (an episode's start, or one reached).
    pub fn retarget(&mut self, env: &ObstacleEnv) {
        self.route.retarget();
        self.planner.retarget();
        if matches!(self.sight, Sight::Map | Sight::Within(_) | Sight::Sonar) {
            self.rebuild(env);
        }
    }

    /// Builds the field of the current waypoint over the known obstacles (after each
    /// retarget, and whenever something new is known).
    fn rebuild(&mut self, env: &ObstacleEnv) {
        let sim = env.simulator();
        let World::Obstacles(o) = sim.world() else {
            self.field = None;
            return;
        };
        let all = o.index.obstacles();
        self.known.resize(all.len(), self.sight == Sight::Map);
        let known: Vec<Obstacle> = (all.iter().zip(&self.known))
            .filter(|(_, k)| **k)
            .map(|(ob, _)| ob.clone())
            .collect();
        let area = o.index.bounds();
        self.field = (o.waypoints_m.get(sim.episode().target))
            .and_then(|w| planner::field(known, *w, &[area.min_m, area.max_m]));
    }

    /// Learns what is now in sight (the sonar's current scan); rebuilds the field if
    /// there is anything new.
    fn look(&mut self, env: &ObstacleEnv, pose: Pose) {
        let World::Obstacles(o) = env.simulator().world() else {
            return;
        };
        let echoes: Vec<[f64; 2]> = (self.echo_map)
            .echo_points(pose, env.ranges())
            .map(|e| e.1)
            .collect();
        let seen = |ob: &Obstacle| match self.sight {
            Sight::Within(m) => distance(ob, pose.at_m) <= m,
            _ => echoes.iter().any(|e| distance(ob, *e) <= ECHO_TOLERANCE_M),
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
    /// to port positive), at the environment's current step (see
    /// [`planner::aim_error`]). None without a goal.
    pub fn heading_error(&mut self, env: &ObstacleEnv) -> Option<f64> {
        let sim = env.simulator();
        let p = sim.position_enu();
        let truth = Pose {
            at_m: [p.x, p.y],
            heading_rad: frames::yaw_of(&sim.attitude_enu()),
        };
        match self.sight {
            Sight::Onboard => (self.planner)
                .step(
                    sim.time_ns(),
                    &env.motion(),
                    env.ranges(),
                    env.beacon_in_use(),
                )
                .ok()
                .flatten(),
            Sight::Echoes => {
                let goal = sim.world().waypoints().get(sim.episode().target).copied();
                self.route.step(truth, env.ranges(), goal)
            }
            Sight::Map | Sight::Within(_) | Sight::Sonar => {
                if self.sight != Sight::Map {
                    self.look(env, truth);
                }
                Some(planner::aim_error(self.field.as_mut()?, truth))
            }
        }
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
        let pose = self
            .planner
            .pose()
            .filter(|_| self.sight == Sight::Onboard)?;
        Some(self.start.error_m(pose, sim))
    }
}

/// How far a dead-reckoned pose (origin where the episode started) is from the
/// simulator's true position: what no vehicle can measure, so only evaluations do.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReckoningCheck {
    /// The true start position, world ENU m.
    start_m: [f64; 2],
}

impl ReckoningCheck {
    /// The check of an episode that starts where `sim` is now.
    pub fn at_start(sim: &Simulator) -> ReckoningCheck {
        let p = sim.position_enu();
        ReckoningCheck {
            start_m: [p.x, p.y],
        }
    }

    /// The horizontal error of `pose`, reckoned at the simulator's current step, m.
    pub fn error_m(&self, pose: Pose, sim: &Simulator) -> f64 {
        let p = sim.position_enu();
        let at = [
            pose.at_m[0] + self.start_m[0],
            pose.at_m[1] + self.start_m[1],
        ];
        (at[0] - p.x).hypot(at[1] - p.y)
    }
}
