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

/// "name[i] is NaN" for the first value of `v` that is not finite.
fn non_finite<T: Copy + Into<f64> + std::fmt::Display>(name: &str, v: &[T]) -> Option<String> {
    let i = v.iter().position(|&x| !x.into().is_finite())?;
    Some(format!("{name}[{i}] is {}", v[i]))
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
    let doubles = [
        ("sensor_mean", &b.sensor_mean),
        ("sensor_var", &b.sensor_var),
        ("motion_mean", &b.motion_mean),
        ("motion_var", &b.motion_var),
        ("episode_returns", &b.episode_returns),
        ("episode_time_s", &b.episode_time_s),
    ];
    let bad = floats
        .iter()
        .find_map(|(name, v)| non_finite(name, v))
        .or_else(|| doubles.iter().find_map(|(name, v)| non_finite(name, v)));
    if let Some(why) = bad {
        return Err(why);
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

#[cfg(test)]
mod tests {
    use super::*;

    const W: Widths = Widths {
        sensor: 2,
        motion: 1,
        actions: 1,
    };

    /// A worker's batch of 2 environments x 3 steps with one episode ended.
    fn batch() -> ExperienceBatch {
        let rows = 6;
        let mut sensor_seen = RunningStats::empty(2);
        sensor_seen.update(&[
            1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0,
        ]);
        let mut motion_seen = RunningStats::empty(1);
        motion_seen.update(&[0.5; 6]);
        let r = Rollout {
            envs: 2,
            steps: 3,
            sensor_len: 2,
            motion_len: 1,
            actions_len: 1,
            sensor: (0..12).map(|i| i as f32 * 0.1).collect(),
            motion: vec![0.0; rows],
            actions: vec![0.3; rows],
            log_probs: vec![-1.0; rows],
            values: vec![0.5; rows],
            rewards: vec![0.1; rows],
            ended: vec![false, false, true, false, false, false],
            next_values: vec![0.5; rows],
            starts: vec![false; rows],
            states: Vec::new(),
            sequence: 3,
            episodes: vec![EpisodeStats {
                seed: 105,
                ending: Ending::Collision,
                steps: 2,
                return_: -3.5,
                waypoints_reached: 0,
                time_s: 0.2,
            }],
            mean_reward: 0.1,
        };
        to_message(&r, 4, &sensor_seen, &motion_seen)
    }

    #[test]
    fn a_batch_comes_back_as_the_rollout_it_was() {
        let b = batch();
        check(&b, W, (100, 10)).unwrap();
        let e = into_experience(b.clone(), W);
        let r = &e.rollout;
        assert_eq!((e.version, r.envs, r.steps), (4, 2, 3));
        assert_eq!(r.sensor, b.sensor);
        assert_eq!(r.episodes[0].ending, Ending::Collision);
        assert_eq!(r.episodes[0].seed, 105);
        // Environment 0 ended at step 1, so it starts anew at step 2.
        assert_eq!(r.starts, [false, false, false, false, true, false]);
        assert_eq!(e.sensor_seen.count, 6.0);
        assert!((e.sensor_seen.mean[0] - 6.0).abs() < 1e-12);
    }

    #[test]
    fn malformed_batches_are_refused_by_name() {
        let refused = |f: &dyn Fn(&mut ExperienceBatch)| {
            let mut b = batch();
            f(&mut b);
            check(&b, W, (100, 10)).unwrap_err()
        };
        assert!(refused(&|b| b.actions.truncate(5)).contains("actions has 5 values"));
        assert!(refused(&|b| b.values[3] = f32::NAN).contains("values[3] is NaN"));
        assert!(refused(&|b| b.motion_var[0] = f64::INFINITY).contains("motion_var[0] is inf"));
        assert!(refused(&|b| b.sensor_var[1] = -1.0).contains("negative"));
        assert!(refused(&|b| b.episode_seeds[0] = 110).contains("episode seed 110 is outside"));
        assert!(refused(&|b| b.episode_endings[0] = 9).contains("episode_endings[0] = 9"));
        assert!(refused(&|b| b.episode_steps.clear()).contains("episode_steps has 0 values"));
        assert!(refused(&|b| b.observed_rows = 5.0).contains("moments are of 5"));
        assert!(refused(&|b| b.envs = 0).contains("no rows"));
        // The network's widths are the learner's: a batch for another network is refused.
        let other = Widths { sensor: 3, ..W };
        assert!(
            check(&batch(), other, (100, 10))
                .unwrap_err()
                .contains("sensor has 12 values")
        );
    }
}
