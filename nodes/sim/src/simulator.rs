//! The simulator: a scenario's vehicle, world, current and episode advanced one
//! control period at a time. Deterministic given the scenario, the seed and the
//! commands; girona_sim and the trainer both drive this.

use crate::SimError;
use crate::current::OceanCurrent;
use crate::dynamics::{Dynamics, State};
use crate::episode::{Ending, Episode, Event, EventKind};
use crate::frames;
use crate::geometry::Footprint;
use crate::navigation::{AhrsSample, Navigation, Reading, Truth};
use crate::scenario::Scenario;
use crate::thrusters::ThrusterBank;
use crate::vehicle::Vehicle;
use crate::world::{EpisodeSeeds, World};
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What drives the vehicle for one control period.
#[derive(Debug, Clone, Copy)]
pub enum Command<'a> {
    /// One setpoint per thruster, in the vehicle file's order, each in [-1, 1]
    /// (values outside are clipped).
    Setpoints(&'a [f64]),
    /// A body wrench (FRD, about the body origin: force N, moment N m) applied
    /// directly, bypassing thrusters and allocation.
    Wrench(Vector6<f64>),
}

/// The running simulation.
#[derive(Debug, Clone)]
pub struct Simulator {
    scenario: Scenario,
    dynamics: Dynamics,
    thrusters: ThrusterBank,
    state: State,
    current: OceanCurrent,
    world: World,
    episode: Episode,
    time_ns: u64,
    next_episode_id: u32,
    /// Thrusters the depth autopilot drives, with the down component of their direction.
    heave: Vec<(usize, f64)>,
    /// Setpoints applied in the last control period (after depth hold).
    applied: Vec<f64>,
    wrench: Vector6<f64>,
    navigation: Navigation,
    /// What the navigation sensors read at the current state.
    reading: Reading,
    /// This episode's depth off the scenario's (`start.depth_jitter_m`), m, down
    /// positive: the depth hold holds it too.
    depth_offset_m: f64,
}

impl Simulator {
    /// A simulator whose first episode is seeded with `seed`; returns it and the
    /// episode's RESET event.
    pub fn new(scenario: Scenario, seed: u64) -> Result<(Simulator, Event), SimError> {
        let vehicle = scenario.vehicle.clone();
        let thrusters = ThrusterBank::new(&vehicle.thrusters);
        let heave = vehicle
            .thrusters
            .iter()
            .enumerate()
            .filter(|(_, t)| t.direction[2].abs() > 0.9)
            .map(|(i, t)| (i, t.direction[2]))
            .collect();
        let layout = World::for_episode(&scenario.spec.world, seed)?;
        let n = thrusters.len();
        let mut sim = Simulator {
            current: OceanCurrent::new(&scenario.spec.current, seed),
            dynamics: Dynamics::new(vehicle),
            thrusters,
            state: State::at_rest(Vector3::zeros(), 0.0),
            world: layout.world,
            episode: Episode {
                id: 0,
                seed,
                start_ns: 0,
                target: 0,
                ended: None,
            },
            time_ns: 0,
            next_episode_id: 0,
            heave,
            applied: vec![0.0; n],
            wrench: Vector6::zeros(),
            navigation: Navigation::new(
                scenario.navigation.clone(),
                scenario.spec.navigation_noise,
            ),
            reading: Reading::default(),
            depth_offset_m: 0.0,
            scenario,
        };
        let event = sim.reset(seed)?;
        Ok((sim, event))
    }

    /// Starts a new episode seeded with `seed` (new maze if generated, start jitter,
    /// current walk) at the current sim time; returns its RESET event.
    pub fn reset(&mut self, seed: u64) -> Result<Event, SimError> {
        let seeds = EpisodeSeeds::new(seed);
        let mut rng = Pcg64Mcg::seed_from_u64(seeds.rest);
        let layout = World::for_episode(&self.scenario.spec.world, seed)?;
        let start = &self.scenario.spec.start;
        let (xy, heading) = match (start.position_m, start.heading_rad, layout.start) {
            (Some(p), Some(h), _) => (p, h),
            (p, h, Some((lp, lh))) => (p.unwrap_or(lp), h.unwrap_or(lh)),
            _ => {
                return Err(SimError::Scenario(
                    "start: position_m and heading_rad are required for this world".into(),
                ));
            }
        };
        let jitter = |r: f64, rng: &mut Pcg64Mcg| {
            if r > 0.0 {
                rng.random_range(-r..=r)
            } else {
                0.0
            }
        };
        let x = xy[0] + jitter(start.position_jitter_m, &mut rng);
        let y = xy[1] + jitter(start.position_jitter_m, &mut rng);
        let yaw = heading + jitter(start.heading_jitter_rad, &mut rng);
        self.depth_offset_m = jitter(start.depth_jitter_m, &mut rng);
        let depth = start.depth_m + self.depth_offset_m;
        self.state = State::at_rest(
            frames::swap_enu_ned(&Vector3::new(x, y, -depth)),
            frames::swap_heading(yaw),
        );
        self.world = layout.world;
        self.current = OceanCurrent::new(&self.scenario.spec.current, seeds.current);
        let randomization = &self.scenario.spec.vehicle_randomization;
        if randomization.is_active() {
            let vehicle = randomization.apply(&self.scenario.vehicle, seeds.vehicle)?;
            self.thrusters = ThrusterBank::new(&vehicle.thrusters);
            self.dynamics = Dynamics::new(vehicle);
        }
        self.thrusters.reset();
        self.applied.fill(0.0);
        self.wrench = Vector6::zeros();
        self.episode = Episode {
            id: self.next_episode_id,
            seed,
            start_ns: self.time_ns,
            target: 0,
            ended: None,
        };
        self.next_episode_id += 1;
        self.navigation.reset(seeds.navigation);
        self.measure();
        Ok(self.episode.event(EventKind::Reset, self.time_ns))
    }

    /// Advances one control period under `command`; returns the events of that step.
    /// A command refused by [`Simulator::validate`] changes nothing.
    pub fn step(&mut self, command: Command) -> Result<Vec<Event>, SimError> {
        self.validate(command)?;
        match command {
            Command::Setpoints(s) => {
                self.applied.copy_from_slice(s);
                self.wrench = Vector6::zeros();
            }
            Command::Wrench(w) => {
                self.applied.fill(0.0);
                self.wrench = w;
            }
        }
        self.apply_depth_hold();
        self.thrusters.command(&self.applied);
        let h = self.scenario.physics_step_ns as f64 * 1e-9;
        let substeps = self.scenario.control_period_ns / self.scenario.physics_step_ns;
        let current = self.current.ned();
        for _ in 0..substeps {
            let mut tau = self.thrusters.step_wrenches(h);
            for t in &mut tau {
                *t += self.wrench;
            }
            self.state = self.dynamics.rk4_step(&self.state, &tau, &current, h);
        }
        self.current
            .advance(self.scenario.control_period_ns as f64 * 1e-9);
        self.time_ns += self.scenario.control_period_ns;
        if !self.state.is_finite() {
            return Err(SimError::Diverged {
                time_s: self.time_ns as f64 * 1e-9,
            });
        }
        self.measure();
        Ok(self.check_episode())
    }

    /// Checks a command without applying it: one finite setpoint per thruster, or a
    /// finite wrench.
    pub fn validate(&self, command: Command) -> Result<(), SimError> {
        let s = match command {
            Command::Setpoints(s) => s,
            Command::Wrench(w) if w.iter().all(|v| v.is_finite()) => return Ok(()),
            Command::Wrench(w) => {
                return Err(SimError::Command(format!("wrench has NaN or inf: {w:?}")));
            }
        };
        if s.len() != self.thrusters.len() {
            return Err(SimError::Command(format!(
                "{} setpoints for {} thrusters ({})",
                s.len(),
                self.thrusters.len(),
                self.thruster_names().join(", ")
            )));
        }
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Command(format!(
                "setpoint {i} ({}) is {}",
                self.thruster_names()[i],
                s[i]
            )));
        }
        Ok(())
    }

    /// Overrides the heave thrusters with the depth autopilot's setpoints.
    fn apply_depth_hold(&mut self) {
        let Some(hold) = &self.scenario.spec.depth_hold else {
            return;
        };
        if self.heave.is_empty() {
            return;
        }
        let down_rate = self
            .state
            .attitude
            .transform_vector(&self.state.velocity.fixed_rows::<3>(0).into_owned())
            .z;
        let target_m = hold.depth_m + self.depth_offset_m;
        let force_down = hold.kp_n_per_m * (target_m - self.state.position_ned_m.z)
            - hold.kd_n_per_m_s * down_rate;
        let share = force_down / self.heave.len() as f64;
        for &(i, down) in &self.heave {
            let spec = &self.thrusters.specs()[i];
            let f = share / down;
            let n = (f.abs() / spec.thrust_coefficient).sqrt().copysign(f);
            self.applied[i] = (n / spec.setpoint_gain).clamp(-1.0, 1.0);
        }
    }

    fn check_episode(&mut self) -> Vec<Event> {
        let mut events = Vec::new();
        if self.episode.ended.is_some() {
            return events;
        }
        let now = self.time_ns;
        let timeout_ns = (self.scenario.spec.episode.timeout_s * 1e9).round() as u64;
        let ending = self
            .world_ending(&mut events)
            .or((now - self.episode.start_ns >= timeout_ns).then_some(Ending::Timeout));
        if let Some(ending) = ending {
            self.episode.ended = Some(ending);
            events.push(self.episode.event(ending.kind(), now));
        }
        events
    }

    /// Collision, waypoints and the end of the pipe; WAYPOINT_REACHED goes to `events`.
    fn world_ending(&mut self, events: &mut Vec<Event>) -> Option<Ending> {
        let p = frames::swap_enu_ned(&self.state.position_ned_m);
        let xy = [p.x, p.y];
        match &self.world {
            World::Obstacles(field) => {
                let hull = &self.scenario.vehicle.hull;
                let footprint = Footprint::new(
                    xy,
                    frames::yaw_of(&self.attitude_enu()),
                    hull.length_m / 2.0,
                    hull.width_m / 2.0,
                );
                if field.index.footprint_hits(&footprint).is_some() {
                    return Some(Ending::Collision);
                }
                if !field.arrived(self.episode.target, xy) {
                    return None;
                }
                events.push(self.episode.event(EventKind::WaypointReached, self.time_ns));
                if self.episode.target + 1 == field.waypoints_m.len() {
                    return Some(Ending::Done);
                }
                self.episode.target += 1;
                None
            }
            World::Pipeline(field) => {
                if self.state.position_ned_m.z >= field.seabed_depth_m {
                    Some(Ending::Collision)
                } else if field.relate(xy).past_end_m > 0.0 {
                    Some(Ending::Done)
                } else {
                    None
                }
            }
        }
    }

    pub fn thruster_names(&self) -> Vec<&str> {
        self.thrusters
            .specs()
            .iter()
            .map(|t| t.name.as_str())
            .collect()
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    pub fn vehicle(&self) -> &Vehicle {
        self.dynamics.vehicle()
    }

    pub fn thrusters(&self) -> &ThrusterBank {
        &self.thrusters
    }

    /// Sim time since the simulator started, ns.
    pub fn time_ns(&self) -> u64 {
        self.time_ns
    }

    /// Setpoints applied in the last control period, after the depth autopilot.
    pub fn applied_setpoints(&self) -> &[f64] {
        &self.applied
    }

    /// What the navigation sensors (DVL, AHRS, pressure) read at the current state.
    pub fn navigation(&self) -> &Reading {
        &self.reading
    }

    /// The navigation sensor models of the current episode.
    pub fn navigation_sensors(&self) -> &Navigation {
        &self.navigation
    }

    /// Height of the body origin over the seabed, m, where the world has one.
    pub fn altitude_m(&self) -> Option<f64> {
        match &self.world {
            World::Pipeline(field) => Some(field.seabed_depth_m - self.state.position_ned_m.z),
            World::Obstacles(_) => None,
        }
    }

    /// The navigation sensors measure the current state.
    fn measure(&mut self) {
        let twist = self.twist_flu();
        let depth_m = self.state.position_ned_m.z;
        let altitude_m = self.altitude_m();
        let truth = Truth {
            time_ns: self.time_ns,
            velocity: twist.fixed_rows::<3>(0).into_owned(),
            ahrs: AhrsSample {
                orientation: self.attitude_enu(),
                angular_velocity: twist.fixed_rows::<3>(3).into_owned(),
                accel_error: Vector3::zeros(),
            },
            depth_m,
            altitude_m,
            gravity_m_s2: self.scenario.vehicle.gravity_m_s2,
            period_s: self.scenario.control_period_ns as f64 * 1e-9,
        };
        self.reading = self.navigation.measure(&truth);
    }

    /// Body origin in world ENU, m.
    pub fn position_enu(&self) -> Vector3<f64> {
        frames::swap_enu_ned(&self.state.position_ned_m)
    }

    /// Attitude FLU -> ENU.
    pub fn attitude_enu(&self) -> UnitQuaternion<f64> {
        frames::attitude_ned_to_enu(&self.state.attitude)
    }

    /// Body velocities FLU: (u, v, w) m/s, (p, q, r) rad/s.
    pub fn twist_flu(&self) -> Vector6<f64> {
        frames::twist_frd_to_flu(&self.state.velocity)
    }

    /// What an accelerometer at the body origin reads (specific force, FLU, m/s^2):
    /// the acceleration relative to free fall, so (0, 0, +g) at rest.
    pub fn specific_force_flu(&self) -> Vector3<f64> {
        let s = &self.state;
        let thrust =
            self.thrusters.allocation() * nalgebra::DVector::from_vec(self.thrusters.thrusts_n());
        let tau = thrust + self.wrench;
        let accel = self
            .dynamics
            .acceleration(&s.velocity, &s.attitude, &tau, &self.current.ned());
        let v = s.velocity.fixed_rows::<3>(0);
        let w = s.velocity.fixed_rows::<3>(3);
        let g = self.scenario.vehicle.gravity_m_s2;
        let gravity_body = s
            .attitude
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, g));
        let kinematic = accel.fixed_rows::<3>(0) + w.cross(&v);
        frames::swap_flu_frd(&(kinematic - gravity_body))
    }
}
