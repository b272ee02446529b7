//! One obstacle-avoidance environment in-process: the simulator, the sonar with its
//! seeded noise, the paper's reward and the policy's encoder, each from its own crate,
//! composed the way the node graph composes them (the scan is taken at the pose the
//! step ends in; episode k of a seed stream is seeded like girona_sim's).

use crate::config::{Strategies, TrainConfig};
use auv_msgs::auv::EpisodeEvent;
use auv_policy::contract::ActionMeta;
use auv_policy::contract::{BeaconEncoderMeta, ObstacleEncoderMeta, PlannerMeta};
use auv_policy::decision::setpoints;
use auv_policy::encoder::{BeaconHold, EncodeError, Guidance, Motion, ObstacleEncoder};
use auv_policy::planner::Planner;
use auv_policy::target::Target;
use auv_reward::reward::InputError;
use auv_reward::reward::approach::Approach;
use auv_reward::reward::obstacle::{ObstacleRewardParams, ObstacleStep, obstacle_reward};
use auv_sensors::beacon::{Beacon, BeaconConfig, BeaconError, BeaconNoise};
use auv_sensors::follow::RateGate;
use auv_sensors::sonar::{Sonar, SonarConfig, SonarError, SonarNoise};
use auv_sim::world::World;
use auv_sim::{Command, Ending, EventKind, Scenario, SimError, Simulator, frames};
use auv_timing::dvl::{DvlHold, DvlLost};
use std::borrow::Cow;

/// Why an environment could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Sonar(#[from] SonarError),
    #[error(transparent)]
    Beacon(#[from] BeaconError),
    #[error(transparent)]
    Reward(#[from] InputError),
    #[error(transparent)]
    Encode(#[from] EncodeError),
    #[error("strategies: the planner input needs the beacon input (beacon: true)")]
    PlannerWithoutBeacon,
    #[error("scenario {0}: the obstacle task needs a maze or generated maze world")]
    NotAMaze(String),
    #[error("scenario {0}: the pipeline task needs a pipeline world")]
    NotAPipeline(String),
    #[error(transparent)]
    Camera(#[from] auv_sensors::camera::CameraError),
    #[error("pipeline reward: {0}")]
    Extractor(String),
}

/// Episode seeds of one environment: `first + k * stride` for its k-th episode, so
/// parallel environments never share a seed.
#[derive(Debug, Clone, Copy)]
pub struct Seeds {
    pub first: u64,
    pub stride: u64,
}

impl Seeds {
    pub fn episode(&self, k: u64) -> u64 {
        self.first.wrapping_add(k.wrapping_mul(self.stride))
    }
}

/// How an episode went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStats {
    pub seed: u64,
    pub ending: Ending,
    pub steps: u32,
    /// Undiscounted sum of rewards.
    pub return_: f64,
    pub waypoints_reached: u32,
    pub time_s: f64,
}

/// One step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    pub reward: f32,
    /// A terminal state of the task (collision, or every waypoint reached).
    pub terminated: bool,
    /// Cut off by the time limit: not terminal, the value is bootstrapped.
    pub truncated: bool,
    /// Set on the step an episode ended; the environment has already reset.
    pub episode: Option<EpisodeStats>,
}

impl Transition {
    /// A step inside an episode.
    pub fn going_on(reward: f64) -> Transition {
        Transition {
            reward: reward as f32,
            terminated: false,
            truncated: false,
            episode: None,
        }
    }

    /// The step that ended an episode: terminal unless the time limit cut it.
    pub fn ended(reward: f64, stats: EpisodeStats) -> Transition {
        let timeout = stats.ending == Ending::Timeout;
        Transition {
            reward: reward as f32,
            terminated: !timeout,
            truncated: timeout,
            episode: Some(stats),
        }
    }
}

impl EpisodeStats {
    /// The episode `sim` is in, ending with `ending`.
    pub fn of(
        sim: &Simulator,
        ending: Ending,
        steps: u32,
        return_: f64,
        waypoints_reached: u32,
    ) -> EpisodeStats {
        EpisodeStats {
            seed: sim.episode().seed,
            ending,
            steps,
            return_,
            waypoints_reached,
            time_s: (sim.time_ns() - sim.episode().start_ns) as f64 * 1e-9,
        }
    }
}

/// An environment's motion input: the simulator's navigation sensors at the current
/// step, read through the DVL hold as policy_node reads dvl/twist and imu/data. While
/// the DVL velocity is lost the velocities read zero and the step flies on zero
/// thrust, as policy_node holds it.
#[derive(Debug, Clone, Default)]
pub struct MotionInput {
    dvl: DvlHold,
    motion: Motion,
    lost: Option<DvlLost>,
}

impl MotionInput {
    /// A new episode: nothing of the last one is held over.
    pub fn reset(&mut self) {
        self.dvl.reset();
    }

    /// Reads the simulator's current step.
    pub fn measure(&mut self, sim: &Simulator) {
        let r = sim.navigation();
        let velocity = self.dvl.velocity(sim.time_ns(), r.dvl.map(|v| [v.x, v.y]));
        let [surge_m_s, sway_m_s] = velocity.clone().unwrap_or([0.0; 2]);
        self.motion = Motion {
            surge_m_s,
            sway_m_s,
            yaw_rate_rad_s: r.ahrs.angular_velocity.z,
            heading_rad: frames::yaw_of(&r.ahrs.orientation),
        };
        self.lost = velocity.err();
    }

    /// The body velocities and heading of the current step.
    pub fn motion(&self) -> Motion {
        self.motion
    }

    /// Whether the DVL velocity is lost at the current step.
    pub fn lost(&self) -> Option<&DvlLost> {
        self.lost.as_ref()
    }

    /// What the vehicle flies for `setpoints`: zero thrust while the DVL is lost.
    pub fn setpoints<'a>(&self, setpoints: &'a [f64]) -> Cow<'a, [f64]> {
        match self.lost {
            Some(_) => Cow::Owned(vec![0.0; setpoints.len()]),
            None => Cow::Borrowed(setpoints),
        }
    }
}

/// An encoded observation, before normalisation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obs {
    pub sensor: Vec<f32>,
    pub motion: Vec<f32>,
}

/// The sonar configuration of a scenario's vehicle (defaults when it has none), as
/// sonar_publisher reads it.
pub fn sonar_config(scenario: &Scenario) -> Result<SonarConfig, SonarError> {
    match scenario.vehicle.sensors.get("sonar") {
        Some(v) => SonarConfig::from_yaml(v),
        None => Ok(SonarConfig::default()),
    }
}

/// The beacon receiver of a scenario's vehicle (defaults when it has none), as
/// beacon_publisher reads it.
pub fn beacon_config(scenario: &Scenario) -> Result<BeaconConfig, BeaconError> {
    match scenario.vehicle.sensors.get("beacon") {
        Some(v) => BeaconConfig::from_yaml(v),
        None => Ok(BeaconConfig::default()),
    }
}

/// A beacon fix older than this is not used, s: at the 10 Hz default that takes
/// about ten lost fixes in a row.
pub const BEACON_MAX_AGE_S: f64 = 1.0;

/// The encoder a scenario's obstacle model needs: its beams, range, waypoints and beacon.
pub fn encoder_meta(
    scenario: &Scenario,
    strategies: &Strategies,
) -> Result<ObstacleEncoderMeta, EnvError> {
    let sonar = sonar_config(scenario)?;
    let waypoints = match &scenario.spec.world {
        auv_sim::scenario::WorldSpec::Maze { waypoints_m, .. } => waypoints_m.len(),
        auv_sim::scenario::WorldSpec::GeneratedMaze { generator, .. } => generator.waypoint_count,
        auv_sim::scenario::WorldSpec::Pipeline { .. }
        | auv_sim::scenario::WorldSpec::GeneratedPipeline { .. } => {
            return Err(EnvError::NotAMaze(scenario.spec.name.clone()));
        }
    };
    Ok(ObstacleEncoderMeta {
        beams: sonar.beam_angles_deg.len(),
        range_max_m: sonar.max_range_m,
        waypoints: if strategies.one_hot_target {
            waypoints
        } else {
            0
        },
        beacon: match strategies.beacon {
            true => Some(BeaconEncoderMeta {
                range_max_m: beacon_config(scenario)?.max_range_m,
                max_age_s: BEACON_MAX_AGE_S,
            }),
            false => None,
        },
        planner: match (strategies.planner, strategies.beacon) {
            (true, true) => Some(planner_meta(&sonar, &beacon_config(scenario)?)),
            (true, false) => return Err(EnvError::PlannerWithoutBeacon),
            (false, _) => None,
        },
    })
}

/// What the onboard planner needs of this sonar and beacon receiver: the beams' centre
/// rays in the body frame, and the echo limit three noise deviations under the
/// maximum range (a beam with no echo reads a little under it).
pub fn planner_meta(sonar: &SonarConfig, beacon: &BeaconConfig) -> PlannerMeta {
    let [x, y_frd, _] = sonar.position_m;
    PlannerMeta {
        // FRD -> FLU flips y, and a mount yaw to starboard is negative in FLU.
        sonar_mount_flu_m: [x, -y_frd],
        beam_bearings_deg: (sonar.beam_angles_deg.iter())
            .map(|b| b - sonar.yaw_deg)
            .collect(),
        echo_max_m: sonar.max_range_m - 3.0 * sonar.range_noise_std_m,
        beacon_range_std_m: beacon.range_noise_std_m,
        beacon_bearing_std_deg: beacon.bearing_noise_std_deg,
    }
}

/// A config's `ppo.envs` environments: environment i's episode k is seeded
/// `first + k * envs + i`.
pub fn vectorised(
    scenario: &Scenario,
    config: &TrainConfig,
    first: u64,
) -> Result<Vec<ObstacleEnv>, EnvError> {
    let n = config.ppo.envs as u64;
    (0..n)
        .map(|i| {
            ObstacleEnv::new(
                scenario,
                config.reward.clone(),
                &config.strategies,
                config.action.clone(),
                Seeds {
                    first: first + i,
                    stride: n,
                },
            )
        })
        .collect()
}

/// The beacon receiver of a beacon environment, run as beacon_publisher and
/// policy_node run it: a fix per gate period at the step's pose, used from the next
/// step on.
struct BeaconSensor {
    beacon: Beacon,
    noise: BeaconNoise,
    gate: RateGate,
    hold: BeaconHold,
    /// The fix the current observation uses.
    in_use: Option<[f64; 2]>,
    /// The fixes' ranges, folded into the approach term's progress.
    approach: Approach,
}

impl BeaconSensor {
    /// A new target from `stamp_ns` on (a waypoint reached).
    fn retarget(&mut self, stamp_ns: u64) {
        self.hold.retarget(stamp_ns);
        self.approach.retarget(stamp_ns);
    }

    /// A new episode from `stamp_ns` on.
    fn reset(&mut self, stamp_ns: u64, episode_seed: u64) {
        self.noise = BeaconNoise::new(episode_seed);
        self.hold.retarget(stamp_ns);
        self.approach.reset(stamp_ns);
    }

    /// The fix the step at the simulator's time uses, then this step's measurement;
    /// returns how far the range shrank since the previous fix, m.
    fn update(&mut self, sim: &Simulator) -> f64 {
        let t = sim.time_ns();
        self.in_use = self.hold.at(t);
        let target = sim.world().waypoints().get(sim.episode().target).copied();
        let (Some(target), true) = (target, self.gate.due(t)) else {
            return 0.0;
        };
        let p = sim.position_enu();
        let yaw = frames::yaw_of(&sim.attitude_enu());
        let Some(fix) = self
            .beacon
            .measure([p.x, p.y], yaw, target, &mut self.noise)
        else {
            return 0.0;
        };
        self.hold.push(t, fix);
        self.approach.fix(t, fix[0].hypot(fix[1]));
        self.approach.take()
    }
}

/// The obstacle-avoidance environment.
pub struct ObstacleEnv {
    sim: Simulator,
    sonar: Sonar,
    noise: SonarNoise,
    encoder: ObstacleEncoder,
    reward: ObstacleRewardParams,
    shaped: bool,
    mapping: ActionMeta,
    seeds: Seeds,
    episodes: u64,
    /// Ranges of the current observation, m, as a LaserScan carries them (f32).
    ranges: Vec<f32>,
    /// The same ranges widened back to f64, as reward_node reads them from the scan.
    ranges_f64: Vec<f64>,
    /// The waypoint tracked, moved by the step's events as the policy's runner moves it.
    target: Target,
    ep_return: f64,
    ep_steps: u32,
    ep_reached: u32,
    /// The observation an episode ended in (before the reset), for bootstrapping.
    final_obs: Obs,
    /// The beacon receiver, for beacon models.
    beacon: Option<BeaconSensor>,
    /// How far the beacon's range shrank over the last step, m.
    beacon_progress_m: f64,
    /// The onboard planner, for models with its input, and its heading error for the
    /// current observation.
    planner: Option<Box<Planner>>,
    planned: Option<f64>,
    navigation: MotionInput,
}

impl ObstacleEnv {
    pub fn new(
        scenario: &Scenario,
        reward: ObstacleRewardParams,
        strategies: &Strategies,
        mapping: ActionMeta,
        seeds: Seeds,
    ) -> Result<ObstacleEnv, EnvError> {
        let meta = encoder_meta(scenario, strategies)?;
        let sonar = Sonar::new(sonar_config(scenario)?)?;
        let first = seeds.episode(0);
        let (sim, _) = Simulator::new(scenario.clone(), first)?;
        let beacon = match &meta.beacon {
            Some(b) => {
                let config = beacon_config(scenario)?;
                Some(BeaconSensor {
                    gate: RateGate::new(config.rate_hz),
                    beacon: Beacon::new(config)?,
                    noise: BeaconNoise::new(first),
                    hold: BeaconHold::new(b),
                    in_use: None,
                    approach: Approach::new(),
                })
            }
            None => None,
        };
        let planner = meta.planner.as_ref().map(|p| Box::new(Planner::new(p)));
        let mut env = ObstacleEnv {
            planner,
            planned: None,
            noise: sonar.noise(first),
            ranges: vec![0.0; sonar.beam_count()],
            ranges_f64: vec![0.0; sonar.beam_count()],
            sim,
            sonar,
            target: Target::new(meta.waypoints),
            encoder: ObstacleEncoder::new(meta),
            reward,
            shaped: strategies.shaped_reward,
            mapping,
            seeds,
            episodes: 0,
            ep_return: 0.0,
            ep_steps: 0,
            ep_reached: 0,
            final_obs: Obs::default(),
            beacon,
            beacon_progress_m: 0.0,
            navigation: MotionInput::default(),
        };
        env.scan()?;
        Ok(env)
    }

    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The vehicle's sonar, as the scenario configures it.
    pub fn sonar(&self) -> &Sonar {
        &self.sonar
    }

    /// The beacon receiver's configuration, for environments that run one.
    pub fn beacon_config(&self) -> Option<&BeaconConfig> {
        self.beacon.as_ref().map(|b| b.beacon.config())
    }

    /// The current sonar ranges, m.
    pub fn ranges(&self) -> &[f32] {
        &self.ranges
    }

    /// The current body velocities and heading, as dvl/twist and imu/data give them.
    pub fn motion(&self) -> Motion {
        self.navigation.motion()
    }

    /// Whether the DVL velocity is lost at this step (the step flies on zero thrust).
    pub fn dvl_lost(&self) -> Option<&DvlLost> {
        self.navigation.lost()
    }

    /// The waypoint the observation's one-hot code names.
    pub fn waypoint(&self) -> usize {
        self.target.waypoint()
    }

    /// The beacon fix the current observation uses (body FLU x-y, m), for beacon models.
    pub fn beacon_in_use(&self) -> Option<[f64; 2]> {
        self.beacon.as_ref().and_then(|b| b.in_use)
    }

    /// The current observation, encoded.
    pub fn observe(&self, obs: &mut Obs) -> Result<(), EnvError> {
        let guidance = Guidance {
            waypoint: self.target.waypoint(),
            beacon: self.beacon_in_use(),
            planner: self.planned,
        };
        (self.encoder).encode(
            &self.ranges,
            &self.motion(),
            guidance,
            &mut obs.sensor,
            &mut obs.motion,
        )?;
        Ok(())
    }

    /// The observation the last finished episode ended in.
    pub fn final_obs(&self) -> &Obs {
        &self.final_obs
    }

    /// Maps `action` through the model's thruster mapping and steps one control period.
    pub fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError> {
        let s = setpoints(&self.mapping, action);
        self.step(&s)
    }

    /// Steps one control period with these thruster setpoints; resets when the
    /// episode ends.
    pub fn step(&mut self, setpoints: &[f64]) -> Result<Transition, EnvError> {
        let setpoints = self.navigation.setpoints(setpoints);
        let events = self.sim.step(Command::Setpoints(&setpoints))?;
        let reached = events.iter().find(|e| e.kind == EventKind::WaypointReached);
        if let (Some(e), Some(b)) = (reached, &mut self.beacon) {
            b.retarget(e.time_ns);
        }
        if let (Some(_), Some(p)) = (reached, &mut self.planner) {
            p.retarget();
        }
        self.scan()?;
        let hull_collision = events.iter().any(|e| e.kind == EventKind::Collision);
        let r = self.reward_for(reached.is_some(), hull_collision)?;
        if let Some(e) = reached {
            self.ep_reached += 1;
            self.target
                .apply(EpisodeEvent::WAYPOINT_REACHED, e.waypoint_index);
        }
        self.ep_return += r;
        self.ep_steps += 1;
        let Some(ending) = self.sim.episode().ended else {
            return Ok(Transition::going_on(r));
        };
        let mut final_obs = std::mem::take(&mut self.final_obs);
        self.observe(&mut final_obs)?;
        self.final_obs = final_obs;
        let stats = EpisodeStats::of(
            &self.sim,
            ending,
            self.ep_steps,
            self.ep_return,
            self.ep_reached,
        );
        self.reset()?;
        Ok(Transition::ended(r, stats))
    }

    /// Jumps to this environment's episode `k` (a resumed run goes on past the seeds
    /// it has used).
    pub fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError> {
        self.episodes = k.saturating_sub(1);
        self.reset()
    }

    /// Starts this environment's next episode.
    pub fn reset(&mut self) -> Result<(), EnvError> {
        self.episodes += 1;
        let seed = self.seeds.episode(self.episodes);
        let event = self.sim.reset(seed)?;
        self.noise = self.sonar.noise(seed);
        if let Some(b) = &mut self.beacon {
            b.reset(event.time_ns, seed);
        }
        if let Some(p) = &mut self.planner {
            p.reset();
        }
        self.navigation.reset();
        self.target.apply(EpisodeEvent::RESET, event.waypoint_index);
        self.ep_return = 0.0;
        self.ep_steps = 0;
        self.ep_reached = 0;
        self.scan()?;
        Ok(())
    }

    /// The paper's reward (eq. 5-6), or the sparse one of the ablation: the arrival
    /// bonus and the collision penalty only.
    fn reward_for(&self, reached: bool, hull_collision: bool) -> Result<f64, EnvError> {
        let p = &self.reward;
        if !self.shaped {
            return Ok(if hull_collision {
                -p.collision_penalty
            } else if reached {
                p.arrival_bonus
            } else {
                0.0
            });
        }
        let m = self.motion();
        let terms = obstacle_reward(
            p,
            &ObstacleStep {
                ranges: &self.ranges_f64,
                max_range_m: self.sonar.config().max_range_m,
                surge_m_s: m.surge_m_s,
                sway_m_s: m.sway_m_s,
                yaw_rate_rad_s: m.yaw_rate_rad_s,
                waypoint_reached: reached,
                hull_collision,
                beacon_progress_m: self.beacon_progress_m,
            },
        )?;
        Ok(terms.total)
    }

    /// Casts the sonar at the current pose and adds the episode's noise; takes the
    /// beacon's fix; steps the planner (as policy_node's runner does).
    fn scan(&mut self) -> Result<(), EnvError> {
        self.navigation.measure(&self.sim);
        self.beacon_progress_m = match &mut self.beacon {
            Some(b) => b.update(&self.sim),
            None => 0.0,
        };
        let p = self.sim.position_enu();
        let yaw = frames::yaw_of(&self.sim.attitude_enu());
        match self.sim.world() {
            World::Obstacles(field) => {
                self.sonar
                    .scan(&field.index, p.x, p.y, yaw, &mut self.ranges_f64)
            }
            World::Pipeline(_) => self.ranges_f64.fill(self.sonar.config().max_range_m),
        }
        self.noise.apply(&mut self.ranges_f64);
        for (o, r) in self.ranges.iter_mut().zip(&mut self.ranges_f64) {
            *o = *r as f32;
            *r = f64::from(*o);
        }
        let (t, m, fix) = (self.sim.time_ns(), self.motion(), self.beacon_in_use());
        self.planned = match &mut self.planner {
            Some(p) => p.step(t, &m, &self.ranges, fix)?,
            None => None,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use auv_geometry::reckoning::Pose;
    use auv_policy::planner::echo_map::EchoMap;
    use auv_sim::geometry::{Obstacle, ObstacleIndex, distance};

    #[test]
    fn the_planners_echo_points_lie_on_what_the_beams_hit() {
        // A wall along x = 6 and a rock off to port; a mount ahead and to starboard,
        // yawed; the vehicle off the origin heading 20 deg.
        let obstacles = vec![
            Obstacle::Segment {
                a_m: [6.0, -20.0],
                b_m: [6.0, 20.0],
            },
            Obstacle::circle(1.0, 6.0, 1.0),
        ];
        let world = ObstacleIndex::new(obstacles.clone()).unwrap();
        let config = SonarConfig {
            position_m: [0.5, 0.3, 0.0],
            yaw_deg: 10.0,
            beam_angles_deg: vec![-60.0, -30.0, 0.0, 30.0, 60.0, 90.0],
            rays_per_beam: 1,
            beam_width_deg: 0.0,
            ..SonarConfig::default()
        };
        let sonar = Sonar::new(config.clone()).unwrap();
        let pose = Pose {
            at_m: [0.5, -0.5],
            heading_rad: 20f64.to_radians(),
        };
        let mut scan = vec![0.0; sonar.beam_count()];
        sonar.scan(&world, 0.5, -0.5, pose.heading_rad, &mut scan);
        let ranges: Vec<f32> = scan.iter().map(|&r| r as f32).collect();
        let map = EchoMap::new(&planner_meta(&config, &BeaconConfig::default()));
        let echoes: Vec<(usize, [f64; 2])> = map.echo_points(pose, &ranges).collect();
        let hits: Vec<usize> = (0..ranges.len()).filter(|&b| ranges[b] < 10.0).collect();
        assert!(hits.len() >= 3 && hits.len() < ranges.len(), "{ranges:?}");
        assert_eq!(echoes.iter().map(|e| e.0).collect::<Vec<_>>(), hits);
        for (_, p) in echoes {
            let nearest = (obstacles.iter())
                .map(|o| distance(o, p))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-5,
                "echo {p:?} is {nearest} m from every obstacle"
            );
        }
    }
}
