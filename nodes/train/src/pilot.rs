//! The map pilot: a reference controller for the obstacle task that reads the map the
//! vehicle never has (the simulator's obstacles) and steers down the shortest free
//! path to the current waypoint. It says how hard a scenario is for this vehicle and
//! its dynamics, apart from what a policy can see: `ppo_train eval --map-pilot` flies
//! it on the same held-out episodes as a model. With a sight limit it knows only the
//! obstacles that came that close, or that the sonar has echoed from: what a vehicle
//! that remembers everything its sensors ever showed it could do at best.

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

/// What the pilot knows of the obstacles.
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
    /// Only the points the sonar's echoes came from, remembered: an occupancy map of
    /// the echoes (at the true pose, so without the drift dead reckoning would add).
    Echoes,
}

/// Radius of the obstacle an echo point stands for, m, and how far apart the kept
/// echo points are at least, m.
const ECHO_RADIUS_M: f64 = 0.25;
const ECHO_SPACING_M: f64 = 0.5;

/// With [`Sight::Echoes`], the field is rebuilt at most this often (control steps)
/// while new echo points come in.
const ECHO_REBUILD_STEPS: u32 = 5;

/// An obstacle is echoed from if an echo point lies this close to it, m: the range
/// noise and the beam's cone (3 deg, 0.26 m across at 10 m).
const ECHO_TOLERANCE_M: f64 = 0.3;

/// The pilot of one episode: what it knows of the map, and the distance field of its
/// current waypoint over that.
pub struct MapPilot {
    sight: Sight,
    /// The vehicle's sonar, whose echoes [`Sight::Sonar`] and [`Sight::Echoes`] learn
    /// from.
    sonar: Sonar,
    /// Which of the world's obstacles the pilot knows.
    known: Vec<bool>,
    /// The echo points kept, world x-y, m ([`Sight::Echoes`]).
    echoes: Vec<[f64; 2]>,
    /// Steps since the field was last rebuilt, and whether echo points came since.
    since_rebuild: u32,
    stale: bool,
    field: Option<DistanceField>,
}

impl MapPilot {
    /// A pilot that knows what `sight` says, of a vehicle with this sonar.
    pub fn new(sight: Sight, sonar: Sonar) -> MapPilot {
        MapPilot {
            sight,
            sonar,
            known: Vec::new(),
            echoes: Vec::new(),
            since_rebuild: 0,
            stale: false,
            field: None,
        }
    }

    /// Starts an episode: with a sight limit nothing is known yet.
    pub fn reset(&mut self, sim: &Simulator) {
        self.known.clear();
        self.echoes.clear();
        self.retarget(sim);
    }

    /// Builds the field of the simulator's current target over the known obstacles
    /// (at an episode's start, after each waypoint reached, and whenever an obstacle
    /// comes into sight).
    pub fn retarget(&mut self, sim: &Simulator) {
        let World::Obstacles(o) = sim.world() else {
            self.field = None;
            return;
        };
        let all = o.index.obstacles();
        self.known.resize(all.len(), self.sight == Sight::Map);
        let known: Vec<Obstacle> = match self.sight {
            Sight::Echoes => (self.echoes.iter())
                .map(|e| Obstacle::circle(e[0], e[1], ECHO_RADIUS_M))
                .collect(),
            _ => (all.iter().zip(&self.known))
                .filter(|(_, k)| **k)
                .map(|(ob, _)| ob.clone())
                .collect(),
        };
        self.since_rebuild = 0;
        self.stale = false;
        let area = o.index.bounds();
        self.field = match (
            o.waypoints_m.get(sim.episode().target),
            ObstacleIndex::new(known),
        ) {
            (Some(&w), Ok(index)) => Some(DistanceField::new(
                &index,
                w,
                &[area.min_m, area.max_m],
                CLEARANCE_M,
                CELL_M,
            )),
            _ => None,
        };
    }

    /// Learns what is now in sight (`ranges`: the sonar's current scan); rebuilds the
    /// field if there is anything new.
    fn look(&mut self, sim: &Simulator, ranges: &[f32]) {
        let World::Obstacles(o) = sim.world() else {
            return;
        };
        let p = sim.position_enu();
        let echoes: Vec<[f64; 2]> = match self.sight {
            Sight::Map => return,
            Sight::Within(_) => Vec::new(),
            Sight::Sonar | Sight::Echoes => {
                let yaw = frames::yaw_of(&sim.attitude_enu());
                self.sonar.echo_points(p.x, p.y, yaw, ranges).collect()
            }
        };
        if self.sight == Sight::Echoes {
            for e in echoes {
                let far = |k: &[f64; 2]| (k[0] - e[0]).hypot(k[1] - e[1]) >= ECHO_SPACING_M;
                if self.echoes.iter().all(far) {
                    self.echoes.push(e);
                    self.stale = true;
                }
            }
            self.since_rebuild += 1;
            if self.stale && self.since_rebuild >= ECHO_REBUILD_STEPS {
                self.retarget(sim);
            }
            return;
        }
        let seen = |ob: &Obstacle| match self.sight {
            Sight::Within(m) => distance(ob, [p.x, p.y]) <= m,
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
            self.retarget(sim);
        }
    }

    /// The bearing of the pilot's aim point from the vehicle's heading, rad (ENU,
    /// to port positive), with the sonar reading `ranges`: walk `LOOKAHEAD_M` down the
    /// field; where the walk ends is the aim. None without a target.
    pub fn heading_error(&mut self, sim: &Simulator, ranges: &[f32]) -> Option<f64> {
        self.look(sim, ranges);
        let field = self.field.as_ref()?;
        let p = sim.position_enu();
        let mut at = [p.x, p.y];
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
        let aim = (at[1] - p.y).atan2(at[0] - p.x);
        Some((aim - frames::yaw_of(&sim.attitude_enu()) + PI).rem_euclid(TAU) - PI)
    }

    /// The [surge, yaw] action at the simulator's state with the sonar reading
    /// `ranges` (see [`action_meta`]): turn towards the aim point of
    /// [`MapPilot::heading_error`], slower the further off it is.
    pub fn action(&mut self, sim: &Simulator, ranges: &[f32]) -> Option<[f32; 2]> {
        let error = self.heading_error(sim, ranges)?;
        let turn = (YAW_GAIN * error - YAW_RATE_GAIN * sim.twist_flu()[5]).clamp(-1.0, 1.0);
        let surge = SURGE * (1.0 - error.abs().min(1.0));
        Some([surge as f32, turn as f32])
    }
}
