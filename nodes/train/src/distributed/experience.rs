//! A worker's rollout as an [`ExperienceBatch`] message and back: the learner gets the
//! rows the model acted on, with what GAE needs (rewards, values, bootstraps,
//! endings), the episodes that ended and the raw observations' moments. Everything a
//! message claims is checked before it becomes a [`Rollout`].

use crate::env::EpisodeStats;
use crate::normalize::RunningStats;
use crate::rollout::Rollout;
use auv_msgs::auv::{EpisodeEvent, ExperienceBatch};
use auv_sim::Ending;

/// A batch the learner trains on: the rollout, and the moments of its raw
/// observations (count, mean, variance per element of each input).
pub struct Experience {
    pub version: u64,
    pub worker_nonce: u64,
    pub rollout: Rollout,
    pub sensor_seen: RunningStats,
    pub motion_seen: RunningStats,
}

/// Input and action widths the learner's network takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Widths {
    pub sensor: usize,
    pub motion: usize,
    pub actions: usize,
}

fn ending_kind(e: Ending) -> u8 {
    match e {
        Ending::Done => EpisodeEvent::DONE,
        Ending::Collision => EpisodeEvent::COLLISION,
        Ending::Timeout => EpisodeEvent::TIMEOUT,
        Ending::PipelineLost => EpisodeEvent::PIPELINE_LOST,
    }
}

fn ending_of(kind: u8) -> Option<Ending> {
    match kind {
        EpisodeEvent::DONE => Some(Ending::Done),
        EpisodeEvent::COLLISION => Some(Ending::Collision),
        EpisodeEvent::TIMEOUT => Some(Ending::Timeout),
        EpisodeEvent::PIPELINE_LOST => Some(Ending::PipelineLost),
        _ => None,
    }
}

/// The message of rollout `r`, collected with model `version`, with the moments of
/// its raw observations; the worker fields and header are the caller's.
pub fn to_message(
    r: &Rollout,
    version: u64,
    sensor_seen: &RunningStats,
    motion_seen: &RunningStats,
) -> ExperienceBatch {
    let e = &r.episodes;
    ExperienceBatch {
        model_version: version,
        envs: r.envs as u32,
        steps: r.steps as u32,
        sensor: r.sensor.clone(),
        motion: r.motion.clone(),
        actions: r.actions.clone(),
        log_probs: r.log_probs.clone(),
        values: r.values.clone(),
        rewards: r.rewards.clone(),
        next_values: r.next_values.clone(),
        ended: r.ended.clone(),
        episode_seeds: e.iter().map(|e| e.seed).collect(),
        episode_endings: e.iter().map(|e| ending_kind(e.ending)).collect(),
        episode_returns: e.iter().map(|e| e.return_).collect(),
        episode_steps: e.iter().map(|e| e.steps).collect(),
        episode_waypoints: e.iter().map(|e| e.waypoints_reached).collect(),
        episode_time_s: e.iter().map(|e| e.time_s).collect(),
        observed_rows: sensor_seen.count,
        sensor_mean: sensor_seen.mean.clone(),
        sensor_var: sensor_seen.var.clone(),
        motion_mean: motion_seen.mean.clone(),
        motion_var: motion_seen.var.clone(),
        mean_reward: r.mean_reward,
        ..ExperienceBatch::default()
    }
}

/// Checks every length, value and seed of `b` against the network's `widths` and the
/// worker's seeds `first .. first + count`; the error says what is wrong in plain
/// words.
pub fn check(b: &ExperienceBatch, widths: Widths, seeds: (u64, u64)) -> Result<(), String> {
    let (envs, steps) = (b.envs as usize, b.steps as usize);
    let rows = envs * steps;
    if rows == 0 {
        return Err(format!("{envs} environments x {steps} steps: no rows"));
    }
    let lengths = [
        ("sensor", b.sensor.len(), rows * widths.sensor),
        ("motion", b.motion.len(), rows * widths.motion),
        ("actions", b.actions.len(), rows * widths.actions),
        ("log_probs", b.log_probs.len(), rows),
        ("values", b.values.len(), rows),
        ("rewards", b.rewards.len(), rows),
        ("next_values", b.next_values.len(), rows),
        ("ended", b.ended.len(), rows),
        ("sensor_mean", b.sensor_mean.len(), widths.sensor),
        ("sensor_var", b.sensor_var.len(), widths.sensor),
        ("motion_mean", b.motion_mean.len(), widths.motion),
        ("motion_var", b.motion_var.len(), widths.motion),
    ];
    for (name, got, want) in lengths {
        if got != want {
            return Err(format!(
                "{name} has {got} values where {envs} environments x {steps} steps of this \
                 network's inputs ({} sensor, {} motion, {} actions) need {want}",
                widths.sensor, widths.motion, widths.actions
            ));
        }
    }
    let episodes = b.episode_seeds.len();
    let per_episode = [
        ("episode_endings", b.episode_endings.len()),
        ("episode_returns", b.episode_returns.len()),
        ("episode_steps", b.episode_steps.len()),
        ("episode_waypoints", b.episode_waypoints.len()),
        ("episode_time_s", b.episode_time_s.len()),
    ];
    for (name, got) in per_episode {
        if got != episodes {
            return Err(format!("{name} has {got} values for {episodes} episodes"));
        }
    }
    let floats = [
        ("sensor", &b.sensor),
        ("motion", &b.motion),
        ("actions", &b.actions),
        ("log_probs", &b.log_probs),
        ("values", &b.values),
        ("rewards", &b.rewards),
        ("next_values", &b.next_values),
    ];
    for (name, v) in floats {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{name}[{i}] is {}", v[i]));
        }
    }
    let moments = [
        ("sensor_mean", &b.sensor_mean),
        ("sensor_var", &b.sensor_var),
        ("motion_mean", &b.motion_mean),
        ("motion_var", &b.motion_var),
        ("episode_returns", &b.episode_returns),
        ("episode_time_s", &b.episode_time_s),
    ];
    for (name, v) in moments {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{name}[{i}] is {}", v[i]));
        }
    }
    if b.sensor_var.iter().chain(&b.motion_var).any(|&v| v < 0.0) {
        return Err("a variance of the observations is negative".into());
    }
    if b.observed_rows != rows as f64 {
        return Err(format!(
            "the moments are of {} observations where the batch has {rows} rows",
            b.observed_rows
        ));
    }
    let (first, count) = seeds;
    if let Some(&s) = b
        .episode_seeds
        .iter()
        .find(|&&s| s < first || s - first >= count)
    {
        return Err(format!(
            "episode seed {s} is outside the worker's seeds {first} .. {}",
            first + count - 1
        ));
    }
    if let Some((i, k)) = b
        .episode_endings
        .iter()
        .enumerate()
        .find(|(_, k)| ending_of(**k).is_none())
    {
        return Err(format!(
            "episode_endings[{i}] = {k} is not DONE, COLLISION, TIMEOUT or PIPELINE_LOST"
        ));
    }
    Ok(())
}

/// The rollout of a batch that passed [`check`] with the same `widths`.
pub fn into_experience(b: ExperienceBatch, widths: Widths) -> Experience {
    let (envs, steps) = (b.envs as usize, b.steps as usize);
    let rows = envs * steps;
    let list = (0..b.episode_seeds.len())
        .map(|i| EpisodeStats {
            seed: b.episode_seeds[i],
            ending: ending_of(b.episode_endings[i]).unwrap_or(Ending::Timeout),
            steps: b.episode_steps[i],
            return_: b.episode_returns[i],
            waypoints_reached: b.episode_waypoints[i],
            time_s: b.episode_time_s[i],
        })
        .collect();
    let mut starts = vec![false; rows];
    starts[envs..].copy_from_slice(&b.ended[..rows - envs]);
    let seen = |mean: Vec<f64>, var: Vec<f64>| RunningStats {
        fixed: vec![false; mean.len()],
        mean,
        var,
        count: b.observed_rows,
        frozen: false,
    };
    Experience {
        version: b.model_version,
        worker_nonce: b.worker_nonce,
        sensor_seen: seen(b.sensor_mean, b.sensor_var),
        motion_seen: seen(b.motion_mean, b.motion_var),
        rollout: Rollout {
            envs,
            steps,
            sensor_len: widths.sensor,
            motion_len: widths.motion,
            actions_len: widths.actions,
            sensor: b.sensor,
            motion: b.motion,
            actions: b.actions,
            log_probs: b.log_probs,
            values: b.values,
            rewards: b.rewards,
            ended: b.ended,
            next_values: b.next_values,
            starts,
            states: Vec::new(),
            sequence: steps,
            episodes: list,
            mean_reward: b.mean_reward,
        },
    }
}
