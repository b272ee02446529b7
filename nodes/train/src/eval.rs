//! Evaluation of an exported model the way the vehicle runs it: the ONNX file through
//! auv_policy's Runner (contract check, encoder, normalisation, tract, mean action,
//! mapping), on episodes whose seeds training never used (start jitter, sonar noise,
//! currents), in parallel over all cores. The map pilot flies the same episodes as the
//! reference a model is measured against.

use crate::config::Strategies;
use crate::env::{EnvError, EpisodeStats, ObstacleEnv, Seeds};
use crate::pilot::{self, MapPilot, ReckoningCheck, Sight};
use auv_msgs::auv::EpisodeEvent;
use auv_policy::contract::EncoderMeta;
use auv_policy::contract::THRUSTERS;
use auv_policy::{Mode, Model, ModelError, Observation, Runner, Sampler, StepError};
use auv_report::recording::Recording;
use auv_reward::reward::obstacle::ObstacleRewardParams;
use auv_sim::world::World;
use auv_sim::{Ending, Scenario};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What flies an evaluated obstacle episode.
#[derive(Debug, Clone, Copy)]
pub enum Flyer<'a> {
    /// An exported model, as policy_node runs it in deterministic mode.
    Model(&'a Path),
    /// The map pilot ([`crate::pilot`]), knowing what its sight says.
    MapPilot(Sight),
}

impl<'a> From<&'a Path> for Flyer<'a> {
    fn from(path: &'a Path) -> Flyer<'a> {
        Flyer::Model(path)
    }
}

impl<'a> From<&'a PathBuf> for Flyer<'a> {
    fn from(path: &'a PathBuf) -> Flyer<'a> {
        Flyer::Model(path)
    }
}

impl Flyer<'_> {
    /// What the report calls it: the model's path, or "map pilot".
    fn name(&self) -> String {
        match self {
            Flyer::Model(p) => p.display().to_string(),
            Flyer::MapPilot(Sight::Map) => "map pilot".into(),
            Flyer::MapPilot(Sight::Within(m)) => format!("map pilot (sight {m} m)"),
            Flyer::MapPilot(Sight::Sonar) => "map pilot (obstacles echoed)".into(),
            Flyer::MapPilot(Sight::Echoes) => "map pilot (echo points)".into(),
            Flyer::MapPilot(Sight::Onboard) => {
                "map pilot (onboard: echo points, dead reckoning, beacon)".into()
            }
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("episode seed {seed}, step {step}: the policy gave no decision: {error}")]
    Step {
        seed: u64,
        step: u32,
        error: StepError,
    },
    #[error("{model} is a model for the {task} task; this evaluation is for {expected} models")]
    Task {
        model: String,
        task: &'static str,
        expected: &'static str,
    },
}

/// One evaluated episode.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeReport {
    pub seed: u64,
    /// done, collision or timeout.
    pub ending: &'static str,
    pub waypoints_reached: u32,
    pub time_s: f64,
    #[serde(rename = "return")]
    pub return_: f64,
    /// The onboard pilot's worst dead-reckoning error in the episode, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_reckoning_error_m: Option<f64>,
}

/// The evaluation of one model on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ObstacleReport {
    pub model: String,
    pub model_version: String,
    pub scenario: String,
    pub episodes: usize,
    pub first_seed: u64,
    /// Every waypoint reached in order without collision.
    pub success_rate: f64,
    pub collision_rate: f64,
    pub timeout_rate: f64,
    /// Mean time of the successful episodes, s.
    pub mean_time_to_finish_s: Option<f64>,
    pub mean_waypoints_reached: f64,
    pub mean_return: f64,
    /// The onboard planner's (the model's or the onboard pilot's) worst
    /// dead-reckoning error over all episodes, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst_reckoning_error_m: Option<f64>,
    /// The median of the episodes' worst dead-reckoning errors, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub median_reckoning_error_m: Option<f64>,
    pub per_episode: Vec<EpisodeReport>,
}

/// The median of `values`; none when empty.
fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some(0.5 * (values[n / 2 - 1] + values[n / 2])),
    }
}

pub(crate) fn ending_name(e: Ending) -> &'static str {
    match e {
        Ending::Done => "done",
        Ending::Collision => "collision",
        Ending::Timeout => "timeout",
        Ending::PipelineLost => "pipeline_lost",
    }
}

/// Runs one episode seeded `seed` with the model's mean actions (or the pilot's);
/// with an onboard planner, also its worst dead-reckoning error, m.
fn episode(
    flyer: Flyer,
    scenario: &Scenario,
    reward: &ObstacleRewardParams,
    seed: u64,
) -> Result<(EpisodeStats, Option<f64>), EvalError> {
    let mut worst: Option<f64> = None;
    let stats = episode_with(flyer, scenario, reward, seed, &mut |step| {
        if let Some(e) = step.reckoning_error_m {
            worst = Some(worst.map_or(e, |w| w.max(e)));
        }
    })?;
    Ok((stats, worst))
}

/// Where the vehicle was after each control step of the episode seeded `seed` as
/// the evaluation flies it: (sim time s, x m, y m) in world ENU, the step that ends
/// the episode left out (the environment has reset by then). What a graph run of
/// the same seed is compared with.
pub fn obstacle_track<'a>(
    flyer: impl Into<Flyer<'a>>,
    scenario: &Scenario,
    reward: &ObstacleRewardParams,
    seed: u64,
) -> Result<Vec<(f64, f64, f64)>, EvalError> {
    Ok(obstacle_recording(flyer, scenario, reward, seed)?.0.track)
}

/// The episode seeded `seed` as the evaluation flies it, in the form a report draws
/// (`auv_report::figure::draw`): the track as [`obstacle_track`], each step's reward,
/// the RESET, WAYPOINT_REACHED and ending events; with the world it ran in.
pub fn obstacle_recording<'a>(
    flyer: impl Into<Flyer<'a>>,
    scenario: &Scenario,
    reward: &ObstacleRewardParams,
    seed: u64,
) -> Result<(Recording, World), EvalError> {
    let event = |t: f64, kind: u8, waypoint: usize| {
        let event = EpisodeEvent {
            kind,
            waypoint_index: waypoint as u32,
            ..Default::default()
        };
        (t, event)
    };
    let mut rec = Recording {
        episode: Some(0),
        episodes: vec![0],
        events: vec![event(0.0, EpisodeEvent::RESET, 0)],
        ..Default::default()
    };
    let mut last_reward = 0.0;
    let stats = episode_with(flyer.into(), scenario, reward, seed, &mut |step| {
        let Some(sim) = step.sim else {
            last_reward = f64::from(step.reward);
            return;
        };
        let t = sim.time_ns() as f64 * 1e-9;
        let p = sim.position_enu();
        rec.track.push((t, p.x, p.y));
        rec.rewards.push((t, f64::from(step.reward)));
        if let Some(i) = step.reached {
            rec.events.push(event(t, EpisodeEvent::WAYPOINT_REACHED, i));
        }
    })?;
    let kind = auv_sim::ros::event_kind(stats.ending.kind());
    let reached = stats.waypoints_reached as usize;
    if kind == EpisodeEvent::DONE {
        // The last step reached the last waypoint and ended the episode.
        let last = reached.saturating_sub(1);
        rec.events
            .push(event(stats.time_s, EpisodeEvent::WAYPOINT_REACHED, last));
    }
    rec.events.push(event(stats.time_s, kind, reached));
    rec.rewards.push((stats.time_s, last_reward));
    // The world the simulator built for this episode seed, as bag_report rebuilds it.
    let world = World::for_episode(&scenario.spec.world, seed)
        .map_err(EnvError::from)?
        .world;
    Ok((rec, world))
}

/// What a step of [`episode_with`] shows its caller.
struct StepView<'a> {
    /// The simulator after the step; none after the last one (the environment has
    /// already reset for the next episode).
    sim: Option<&'a auv_sim::Simulator>,
    reward: f32,
    /// The waypoint the step reached, if any (before the last step).
    reached: Option<usize>,
    /// How far the onboard planner's dead reckoning (the model's or the onboard
    /// pilot's) was off before the step, m.
    reckoning_error_m: Option<f64>,
}

/// What decides each step of an evaluated episode.
enum Controller {
    /// With the check of its planner's dead reckoning, for models that have one.
    Model(Box<Runner>, ReckoningCheck),
    Pilot(Box<MapPilot>),
}

/// [`episode`], calling `after_step` after every step.
fn episode_with(
    flyer: Flyer,
    scenario: &Scenario,
    reward: &ObstacleRewardParams,
    seed: u64,
    after_step: &mut dyn FnMut(StepView),
) -> Result<EpisodeStats, EvalError> {
    let seeds = Seeds {
        first: seed,
        stride: 1,
    };
    let (mut env, mut controller) = match flyer {
        Flyer::Model(path) => {
            let model = Model::load(path)?;
            // The environment's own encoder is not used (the runner encodes with the
            // model's), but a beacon model needs the environment to run the receiver.
            let strategies = Strategies {
                beacon: matches!(
                    &model.meta().encoder,
                    EncoderMeta::Obstacle(e) if e.beacon.is_some()
                ),
                ..Strategies::default()
            };
            let mapping = model.meta().action.clone();
            let env = ObstacleEnv::new(scenario, reward.clone(), &strategies, mapping, seeds)?;
            let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, seed));
            runner.reset(env.waypoint());
            let check = ReckoningCheck::at_start(env.simulator());
            (env, Controller::Model(Box::new(runner), check))
        }
        Flyer::MapPilot(sight) => {
            let strategies = Strategies {
                beacon: sight.needs_beacon(),
                ..Strategies::default()
            };
            let mapping = pilot::action_meta();
            let env = ObstacleEnv::new(scenario, reward.clone(), &strategies, mapping, seeds)?;
            let mut pilot = MapPilot::new(sight, &env);
            pilot.reset(&env);
            (env, Controller::Pilot(Box::new(pilot)))
        }
    };
    for step in 0.. {
        let before = env.waypoint();
        let mut reckoning_error_m = None;
        let t = match &mut controller {
            // Without DVL velocity policy_node makes no decision: zero thrust, no model step.
            Controller::Model(..) if env.dvl_lost().is_some() => env.step(&[0.0; THRUSTERS])?,
            Controller::Model(runner, check) => {
                let decision = runner
                    .step(Observation::Obstacle {
                        stamp_ns: env.simulator().time_ns(),
                        ranges: env.ranges(),
                        motion: env.motion(),
                        beacon: env.beacon_in_use(),
                    })
                    .map_err(|error| EvalError::Step { seed, step, error })?
                    .decision;
                reckoning_error_m = runner
                    .planner_pose()
                    .map(|pose| check.error_m(pose, env.simulator()));
                env.step(&decision.setpoints)?
            }
            Controller::Pilot(p) => {
                // The environment maps it through the pilot's own action mapping.
                let action = p.action(&env).unwrap_or([0.0; 2]);
                reckoning_error_m = p.reckoning_error_m(env.simulator());
                env.step_action(&action)?
            }
        };
        if let Some(stats) = t.episode {
            after_step(StepView {
                sim: None,
                reward: t.reward,
                reached: None,
                reckoning_error_m,
            });
            return Ok(stats);
        }
        let reached = (env.waypoint() != before).then_some(before);
        after_step(StepView {
            sim: Some(env.simulator()),
            reward: t.reward,
            reached,
            reckoning_error_m,
        });
        if reached.is_some() {
            match &mut controller {
                Controller::Model(runner, _) => runner.waypoint_reached(before),
                Controller::Pilot(p) => p.retarget(&env),
            }
        }
    }
    unreachable!("an episode ends by its time limit")
}

/// Evaluates an obstacle model (or the map pilot) over `episodes` episodes seeded
/// `first_seed`, `first_seed + 1`, ...
pub fn evaluate_obstacle<'a>(
    flyer: impl Into<Flyer<'a>>,
    scenario: &Scenario,
    reward: &ObstacleRewardParams,
    episodes: usize,
    first_seed: u64,
) -> Result<ObstacleReport, EvalError> {
    let flyer = flyer.into();
    let model_version = match flyer {
        Flyer::Model(path) => {
            let model = Model::load(path)?;
            if model.meta().task != auv_policy::Task::Obstacle {
                return Err(EvalError::Task {
                    model: path.display().to_string(),
                    task: model.meta().task.name(),
                    expected: "obstacle",
                });
            }
            model.meta().version.clone()
        }
        Flyer::MapPilot(_) => "map-pilot".into(),
    };
    let (results, reckoning): (Vec<EpisodeStats>, Vec<Option<f64>>) = (0..episodes as u64)
        .into_par_iter()
        .map(|k| episode(flyer, scenario, reward, first_seed + k))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let n = episodes.max(1) as f64;
    let rate = |e: Ending| results.iter().filter(|r| r.ending == e).count() as f64 / n;
    let done: Vec<f64> = results
        .iter()
        .filter(|r| r.ending == Ending::Done)
        .map(|r| r.time_s)
        .collect();
    Ok(ObstacleReport {
        model: flyer.name(),
        model_version,
        scenario: scenario.spec.name.clone(),
        episodes,
        first_seed,
        success_rate: rate(Ending::Done),
        collision_rate: rate(Ending::Collision),
        timeout_rate: rate(Ending::Timeout),
        mean_time_to_finish_s: (!done.is_empty())
            .then(|| done.iter().sum::<f64>() / done.len() as f64),
        mean_waypoints_reached: results
            .iter()
            .map(|r| f64::from(r.waypoints_reached))
            .sum::<f64>()
            / n,
        mean_return: results.iter().map(|r| r.return_).sum::<f64>() / n,
        worst_reckoning_error_m: reckoning.iter().flatten().copied().reduce(f64::max),
        median_reckoning_error_m: median(reckoning.iter().flatten().copied().collect()),
        per_episode: results
            .iter()
            .zip(&reckoning)
            .map(|(r, &worst_reckoning_error_m)| EpisodeReport {
                seed: r.seed,
                ending: ending_name(r.ending),
                waypoints_reached: r.waypoints_reached,
                time_s: r.time_s,
                return_: r.return_,
                worst_reckoning_error_m,
            })
            .collect(),
    })
}
