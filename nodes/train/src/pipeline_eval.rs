//! Evaluation of an exported pipeline model the way the vehicle runs it: the ONNX
//! file through auv_policy's Runner (contract check, image encoder, normalisation,
//! tract with the LSTM state carried, mean action, mapping) on episodes whose
//! pipes, water and start jitter come from seeds training never used. What it
//! measures comes from the world's geometry, which the policy never sees: the
//! heading error to the pipe, the distance off its centre line, whether the pipe is
//! in the camera's view, and how far along it the vehicle got before losing it (out
//! of view for the reward's `lost_frames` frames in a row). Episodes run as
//! girona_sim runs them, to the pipe's end or the time limit, whatever happens on
//! the way ([`LossRule::Never`]), so the fraction in view is over the whole episode.

use crate::env::EnvError;
use crate::env::Seeds;
use crate::eval::{EvalError, ending_name};
use crate::pipeline_env::{LossRule, PIPE_END_MARGIN_M, PipelineEnv, PipelineRewardSetup};
use auv_policy::contract::THRUSTERS;
use auv_policy::{Mode, Model, Observation, Runner, Sampler};
use auv_sensors::camera::Appearance;
use auv_sim::{Ending, Scenario};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// One evaluated episode.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineEpisodeReport {
    pub seed: u64,
    /// done (past the pipe's end), collision (the seabed) or timeout.
    pub ending: &'static str,
    /// The pipe was out of view for `lost_frames` frames in a row at some point.
    pub lost: bool,
    pub time_s: f64,
    #[serde(rename = "return")]
    pub return_: f64,
    /// Along the pipe from where the episode started to where it was first lost (or
    /// the episode ended), m.
    pub distance_followed_m: f64,
    pub mean_abs_heading_error_deg: f64,
    pub mean_offset_m: f64,
    pub in_view_fraction: f64,
    /// Distance to the pipe's centre line at the last step, m.
    pub end_offset_m: f64,
    pub steps: u32,
    /// The look families the episode drew (where the scenario has families).
    #[serde(skip_serializing_if = "Looks::is_empty")]
    pub looks: Looks,
}

/// A pass of the pipe's end counts as reaching it only this close to the centre line,
/// m: the camera sees about 2 m to each side of its look-ahead point, while a vehicle
/// that lost the pipe and flies on can cross the line past the end tens of metres off
/// it (girona_sim's DONE, which ends the episode all the same).
pub const END_ON_PIPE_M: f64 = 3.0;

impl PipelineEpisodeReport {
    /// Whether the episode passed the pipe's end on the pipe (DONE within
    /// [`END_ON_PIPE_M`] of its centre line).
    pub fn reached_end(&self) -> bool {
        self.passed_end() && self.end_offset_m <= END_ON_PIPE_M
    }

    /// Whether the simulator ended the episode past the pipe's end, wherever the
    /// vehicle was.
    pub fn passed_end(&self) -> bool {
        self.ending == ending_name(Ending::Done)
    }
}

/// The names of the families one episode's look was drawn from.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Looks {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pipe: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seabed: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light: Option<String>,
}

impl Looks {
    /// The kinds of family, in report order.
    const KINDS: [&'static str; 3] = ["pipe", "seabed", "light"];

    fn is_empty(&self) -> bool {
        *self == Looks::default()
    }

    /// The family of `kind` (one of [`Looks::KINDS`]).
    fn of(&self, kind: &str) -> Option<&String> {
        match kind {
            "pipe" => self.pipe.as_ref(),
            "seabed" => self.seabed.as_ref(),
            _ => self.light.as_ref(),
        }
    }
}

/// The episodes that drew one family, summed up: which looks the policy fails on.
#[derive(Debug, Clone, Serialize)]
pub struct LookStats {
    /// pipe, seabed or light.
    pub kind: &'static str,
    pub name: String,
    pub episodes: usize,
    /// Over every step of these episodes.
    pub in_view_fraction: f64,
    /// Reached the pipe's end on it.
    pub done_rate: f64,
    pub lost_rate: f64,
}

/// The evaluation of one pipeline model on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineReport {
    pub model: String,
    pub model_version: String,
    pub scenario: String,
    pub episodes: usize,
    pub first_seed: u64,
    /// Over every step of every episode.
    pub mean_abs_heading_error_deg: f64,
    pub mean_offset_m: f64,
    pub in_view_fraction: f64,
    pub mean_distance_followed_m: f64,
    /// Episodes that reached the pipe's end on it
    /// ([`PipelineEpisodeReport::reached_end`]).
    pub done_rate: f64,
    /// Episodes the simulator ended past the pipe's end, wherever the vehicle was
    /// (what `done_rate` counted before 2026-12-25).
    pub passed_end_rate: f64,
    /// Episodes that lost the pipe somewhere (out of view for `lost_frames` frames in
    /// a row).
    pub lost_rate: f64,
    pub mean_return: f64,
    /// Per look family, in the order families first appear (empty without families).
    pub by_look: Vec<LookStats>,
    pub per_episode: Vec<PipelineEpisodeReport>,
}

/// Where the vehicle was after each control step of the episode seeded `seed` as the
/// evaluation flies it: (sim time s, x m, y m) in world ENU, the step that ends the
/// episode left out. What a graph run of the same seed is compared with.
pub fn pipeline_track(
    model_path: &Path,
    scenario: &Scenario,
    reward: &PipelineRewardSetup,
    seed: u64,
) -> Result<Vec<(f64, f64, f64)>, EvalError> {
    let mut track = Vec::new();
    episode(model_path, scenario, reward, seed, &mut |sim| {
        let p = sim.position_enu();
        track.push((sim.time_ns() as f64 * 1e-9, p.x, p.y));
    })?;
    Ok(track)
}

/// Runs one episode seeded `seed` with the model's mean actions, calling
/// `after_step` with the simulator after every step but the last.
fn episode(
    model_path: &Path,
    scenario: &Scenario,
    reward: &PipelineRewardSetup,
    seed: u64,
    after_step: &mut dyn FnMut(&auv_sim::Simulator),
) -> Result<PipelineEpisodeReport, EvalError> {
    let model = Model::load(model_path)?;
    let mapping = model.meta().action.clone();
    // The runner encodes the frames as the node does; the environment's own encoder
    // is not used.
    let mut env = PipelineEnv::new(
        scenario,
        reward.clone(),
        false,
        mapping,
        Seeds {
            first: seed,
            stride: 1,
        },
    )?;
    env.set_loss_rule(LossRule::Never);
    let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, seed));
    runner.reset(0);
    let start_along = env.truth().relation.along_m;
    // The last metres leave the view before the vehicle passes the end: no loss there.
    let end_m = match env.simulator().world() {
        auv_sim::world::World::Pipeline(f) => f.length_m() - PIPE_END_MARGIN_M,
        auv_sim::world::World::Obstacles(_) => f64::INFINITY,
    };
    let (mut heading, mut offset, mut seen, mut along) = (0.0, 0.0, 0u32, start_along);
    // The last step's distance to the centre line (the environment has reset by the
    // time the step that ended the episode returns).
    let mut end_offset_m = env.truth().relation.distance_m;
    // Frames in a row with the pipe out of view; the distance where that first
    // reached `lost_frames`.
    let (mut unseen, mut lost_at) = (0u32, None);
    for step in 0.. {
        // Without DVL velocity policy_node makes no decision: zero thrust, no model step.
        let t = if env.dvl_lost().is_some() {
            env.step(&[0.0; THRUSTERS])?
        } else {
            let decision = runner
                .step(Observation::Pipeline {
                    image: env.image(),
                    motion: env.motion(),
                })
                .map_err(|error| EvalError::Step { seed, step, error })?
                .decision;
            env.step(&decision.setpoints)?
        };
        if let Some(stats) = t.episode {
            let n = f64::from(step.max(1));
            return Ok(PipelineEpisodeReport {
                seed,
                ending: ending_name(stats.ending),
                lost: lost_at.is_some(),
                time_s: stats.time_s,
                return_: stats.return_,
                distance_followed_m: lost_at.unwrap_or(along) - start_along,
                mean_abs_heading_error_deg: (heading / n).to_degrees(),
                mean_offset_m: offset / n,
                in_view_fraction: f64::from(seen) / n,
                end_offset_m,
                steps: stats.steps,
                looks: Looks::default(),
            });
        }
        after_step(env.simulator());
        let truth = env.truth();
        heading += truth.heading_error_rad.abs();
        offset += truth.relation.distance_m;
        end_offset_m = truth.relation.distance_m;
        seen += u32::from(truth.in_view);
        along = truth.relation.along_m;
        unseen = if truth.in_view { 0 } else { unseen + 1 };
        if unseen == reward.reward.lost_frames && lost_at.is_none() && along < end_m {
            lost_at = Some(along);
        }
    }
    unreachable!("an episode ends by its time limit")
}

/// Evaluates a pipeline model over `episodes` episodes seeded `first_seed`,
/// `first_seed + 1`, ...
pub fn evaluate_pipeline(
    model_path: &Path,
    scenario: &Scenario,
    reward: &PipelineRewardSetup,
    episodes: usize,
    first_seed: u64,
) -> Result<PipelineReport, EvalError> {
    let model = Model::load(model_path)?;
    if model.meta().task != auv_policy::Task::Pipeline {
        return Err(EvalError::Task {
            model: model_path.display().to_string(),
            task: model.meta().task.name(),
            expected: "pipeline",
        });
    }
    let appearance = Appearance::from_mapping(&scenario.spec.appearance).map_err(EnvError::from)?;
    let mut results: Vec<PipelineEpisodeReport> = (0..episodes as u64)
        .into_par_iter()
        .map(|k| episode(model_path, scenario, reward, first_seed + k, &mut |_| {}))
        .collect::<Result<_, _>>()?;
    for r in &mut results {
        let [pipe, seabed, light] = appearance.families(r.seed).map(|f| f.map(str::to_owned));
        r.looks = Looks {
            pipe,
            seabed,
            light,
        };
    }
    let n = episodes.max(1) as f64;
    let steps = results
        .iter()
        .map(|r| f64::from(r.steps))
        .sum::<f64>()
        .max(1.0);
    let weighted = |f: fn(&PipelineEpisodeReport) -> f64| {
        results
            .iter()
            .map(|r| f(r) * f64::from(r.steps))
            .sum::<f64>()
            / steps
    };
    let rate = |f: &dyn Fn(&PipelineEpisodeReport) -> bool| {
        results.iter().filter(|r| f(r)).count() as f64 / n
    };
    Ok(PipelineReport {
        model: model_path.display().to_string(),
        model_version: model.meta().version.clone(),
        scenario: scenario.spec.name.clone(),
        episodes,
        first_seed,
        mean_abs_heading_error_deg: weighted(|r| r.mean_abs_heading_error_deg),
        mean_offset_m: weighted(|r| r.mean_offset_m),
        in_view_fraction: weighted(|r| r.in_view_fraction),
        mean_distance_followed_m: results.iter().map(|r| r.distance_followed_m).sum::<f64>() / n,
        done_rate: rate(&PipelineEpisodeReport::reached_end),
        passed_end_rate: rate(&PipelineEpisodeReport::passed_end),
        lost_rate: rate(&|r| r.lost),
        mean_return: results.iter().map(|r| r.return_).sum::<f64>() / n,
        by_look: by_look(&results),
        per_episode: results,
    })
}

/// [`LookStats`] of every family the episodes drew.
fn by_look(results: &[PipelineEpisodeReport]) -> Vec<LookStats> {
    let mut stats = Vec::new();
    for kind in Looks::KINDS {
        let mut names: Vec<&String> = Vec::new();
        for r in results {
            if let Some(name) = r.looks.of(kind)
                && !names.contains(&name)
            {
                names.push(name);
            }
        }
        for name in names {
            let drew: Vec<&PipelineEpisodeReport> = results
                .iter()
                .filter(|r| r.looks.of(kind) == Some(name))
                .collect();
            let n = drew.len() as f64;
            let steps: f64 = drew
                .iter()
                .map(|r| f64::from(r.steps))
                .sum::<f64>()
                .max(1.0);
            stats.push(LookStats {
                kind,
                name: name.clone(),
                episodes: drew.len(),
                in_view_fraction: drew
                    .iter()
                    .map(|r| r.in_view_fraction * f64::from(r.steps))
                    .sum::<f64>()
                    / steps,
                done_rate: drew.iter().filter(|r| r.reached_end()).count() as f64 / n,
                lost_rate: drew.iter().filter(|r| r.lost).count() as f64 / n,
            });
        }
    }
    stats
}
