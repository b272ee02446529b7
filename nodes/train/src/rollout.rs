//! A rollout of (steps, envs) transitions from the vectorised environments, stored
//! row-major the way GAE and the minibatches read it, with the bootstrap value of each
//! step (see [`crate::ppo::gae`]).

use crate::env::{EnvError, EpisodeStats, Obs, ObstacleEnv, Transition};
use crate::normalize::{RewardScale, RunningStats};
use crate::pipeline_env::PipelineEnv;
use auv_policy::contract::NormalizationMeta;
use auv_policy::decision::gaussian_log_prob;
use auv_policy::encoder::normalize_observation;
use burn::prelude::*;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// Observation statistics of both inputs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObsStats {
    pub sensor: RunningStats,
    pub motion: RunningStats,
    pub clip: f32,
    /// When set, the moments of every raw observation folded in, whatever the
    /// statistics above do with them (a rollout worker normalises with its model's
    /// frozen statistics and sends these to the learner).
    #[serde(skip)]
    pub observed: Option<(RunningStats, RunningStats)>,
}

impl ObsStats {
    /// Folds one step's raw observations (rows one after another) in.
    pub fn observe(&mut self, sensor: &[f32], motion: &[f32]) {
        self.sensor.update(sensor);
        self.motion.update(motion);
        if let Some((s, m)) = &mut self.observed {
            s.update(sensor);
            m.update(motion);
        }
    }

    /// The statistics as the model carries them (`auv.normalization`).
    pub fn meta(&self) -> NormalizationMeta {
        NormalizationMeta {
            clip: self.clip,
            sensor: self.sensor.stats(),
            motion: self.motion.stats(),
        }
    }
}

/// Normalises one raw observation into the two rows, as the policy node does.
fn normalise_into(meta: &NormalizationMeta, obs: &Obs, sensor: &mut [f32], motion: &mut [f32]) {
    sensor.copy_from_slice(&obs.sensor);
    motion.copy_from_slice(&obs.motion);
    normalize_observation(meta, sensor, motion);
}

/// The storage of one rollout.
pub struct Rollout {
    pub envs: usize,
    pub steps: usize,
    pub sensor_len: usize,
    pub motion_len: usize,
    pub actions_len: usize,
    /// Normalised inputs, [steps * envs, len].
    pub sensor: Vec<f32>,
    pub motion: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    pub ended: Vec<bool>,
    pub next_values: Vec<f32>,
    /// An episode starts at this row (a recurrent policy's state is zeroed before it).
    pub starts: Vec<bool>,
    /// A recurrent policy's state before every `sequence`-th step, per environment:
    /// entry `k * envs + i` is environment i's before step `k * sequence`.
    pub states: Vec<Vec<f32>>,
    /// Steps between two stored states (the whole rollout when there are none).
    pub sequence: usize,
    /// Episodes that ended during the rollout.
    pub episodes: Vec<EpisodeStats>,
    /// Mean reward per step before scaling.
    pub mean_reward: f64,
}

/// What computes the policy's mean and value for a batch of normalised rows.
pub trait Policy {
    /// sensor [n, B], motion [n, M] -> (mean [n, A], value [n]).
    fn evaluate(&self, sensor: &[f32], motion: &[f32]) -> (Vec<f32>, Vec<f32>);
    fn log_std(&self) -> Vec<f32>;
}

/// What samples a rollout: a policy with a state per environment that it carries
/// from step to step (none for a feed-forward one).
pub trait RolloutPolicy {
    type State;
    /// The state of `envs` environments at their episodes' start.
    fn initial(&self, envs: usize) -> Self::State;
    /// One step of every environment: (mean [n, A], value [n]); the state advances,
    /// zeroed first where `starts` says an episode begins.
    fn act(
        &self,
        sensor: &[f32],
        motion: &[f32],
        state: &mut Self::State,
        starts: &[bool],
    ) -> (Vec<f32>, Vec<f32>);
    /// The values of observations of environments `envs` (in that order) after
    /// their current state (zero where `starts`), without advancing it.
    fn values(
        &self,
        sensor: &[f32],
        motion: &[f32],
        state: &Self::State,
        envs: &[usize],
        starts: &[bool],
    ) -> Vec<f32>;
    /// Each environment's state as floats (empty for a feed-forward policy).
    fn snapshot(&self, state: &Self::State) -> Vec<Vec<f32>>;
    fn log_std(&self) -> Vec<f32>;
}

impl<P: Policy> RolloutPolicy for P {
    type State = ();

    fn initial(&self, _envs: usize) {}

    fn act(&self, sensor: &[f32], motion: &[f32], _: &mut (), _: &[bool]) -> (Vec<f32>, Vec<f32>) {
        self.evaluate(sensor, motion)
    }

    fn values(&self, sensor: &[f32], motion: &[f32], _: &(), _: &[usize], _: &[bool]) -> Vec<f32> {
        self.evaluate(sensor, motion).1
    }

    fn snapshot(&self, _: &()) -> Vec<Vec<f32>> {
        Vec::new()
    }

    fn log_std(&self) -> Vec<f32> {
        Policy::log_std(self)
    }
}

/// An environment a rollout steps: the obstacle or the pipeline task.
pub trait Environment: Send {
    /// The current observation, encoded.
    fn observe(&mut self, obs: &mut Obs) -> Result<(), EnvError>;
    /// Steps one control period with the model's action; resets when the episode ends.
    fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError>;
    /// The observation the last finished episode ended in.
    fn final_obs(&self) -> &Obs;
    /// Starts afresh at episode `k` of the environment's seed sequence (a resumed run
    /// goes on past the episodes already used).
    fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError>;
}

impl<E: Environment + ?Sized> Environment for Box<E> {
    fn observe(&mut self, obs: &mut Obs) -> Result<(), EnvError> {
        (**self).observe(obs)
    }
    fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError> {
        (**self).step_action(action)
    }
    fn final_obs(&self) -> &Obs {
        (**self).final_obs()
    }
    fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError> {
        (**self).start_at_episode(k)
    }
}

impl Environment for ObstacleEnv {
    fn observe(&mut self, obs: &mut Obs) -> Result<(), EnvError> {
        ObstacleEnv::observe(self, obs)
    }
    fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError> {
        ObstacleEnv::step_action(self, action)
    }
    fn final_obs(&self) -> &Obs {
        ObstacleEnv::final_obs(self)
    }
    fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError> {
        ObstacleEnv::start_at_episode(self, k)
    }
}

impl Environment for PipelineEnv {
    fn observe(&mut self, obs: &mut Obs) -> Result<(), EnvError> {
        PipelineEnv::observe(self, obs)
    }
    fn step_action(&mut self, action: &[f32]) -> Result<Transition, EnvError> {
        PipelineEnv::step_action(self, action)
    }
    fn final_obs(&self) -> &Obs {
        PipelineEnv::final_obs(self)
    }
    fn start_at_episode(&mut self, k: u64) -> Result<(), EnvError> {
        PipelineEnv::start_at_episode(self, k)
    }
}

/// Where a rollout's environments stand between rollouts: a recurrent policy's
/// state and which environments start a new episode at their next step.
pub struct Carry<S> {
    pub state: S,
    pub starts: Vec<bool>,
}

impl Rollout {
    /// Steps every environment `steps` times with actions sampled from `policy`,
    /// folding each step's raw observations into `stats` before normalising them, and
    /// scaling the stored rewards with `scale` (episode returns stay unscaled). A
    /// recurrent policy's state is kept in `carry` and stored before every
    /// `sequence`-th step.
    ///
    /// The whole rollout runs on one of rayon's worker threads, so that stepping the
    /// environments in parallel at every step is a fork and join among workers that
    /// are awake, not a wake-up of the pool from outside it (which cost about a third
    /// of the obstacle task's rollout time).
    #[allow(clippy::too_many_arguments)]
    pub fn collect<E: Environment, P: RolloutPolicy + Sync>(
        envs: &mut [E],
        steps: usize,
        sequence: usize,
        policy: &P,
        carry: &mut Carry<P::State>,
        stats: &mut ObsStats,
        scale: Option<&mut RewardScale>,
        rng: &mut Pcg64Mcg,
    ) -> Result<Rollout, EnvError>
    where
        P::State: Send,
    {
        rayon::scope(|_| {
            let mut scale = scale;
            let n = envs.len();
            let mut raw = vec![Obs::default(); n];
            for (e, o) in envs.iter_mut().zip(&mut raw) {
                e.observe(o)?;
            }
            let (b, m) = (raw[0].sensor.len(), raw[0].motion.len());
            let log_std = policy.log_std();
            let a = log_std.len();
            let total = steps * n;
            let mut r = Rollout {
                envs: n,
                steps,
                sensor_len: b,
                motion_len: m,
                actions_len: a,
                sensor: vec![0.0; total * b],
                motion: vec![0.0; total * m],
                actions: vec![0.0; total * a],
                log_probs: vec![0.0; total],
                values: vec![0.0; total],
                rewards: vec![0.0; total],
                ended: vec![false; total],
                next_values: vec![0.0; total],
                starts: vec![false; total],
                states: Vec::new(),
                sequence,
                episodes: Vec::new(),
                mean_reward: 0.0,
            };
            let mut terminal = vec![false; total];
            for t in 0..steps {
                let rows = t * n..(t + 1) * n;
                if t % sequence == 0 {
                    r.states.extend(policy.snapshot(&carry.state));
                }
                r.starts[rows.clone()].copy_from_slice(&carry.starts);
                let flat_s: Vec<f32> = raw.iter().flat_map(|o| o.sensor.iter().copied()).collect();
                let flat_m: Vec<f32> = raw.iter().flat_map(|o| o.motion.iter().copied()).collect();
                stats.observe(&flat_s, &flat_m);
                let meta = stats.meta();
                for (i, o) in raw.iter().enumerate() {
                    let row = t * n + i;
                    let (s, mo) = (
                        &mut r.sensor[row * b..(row + 1) * b],
                        &mut r.motion[row * m..(row + 1) * m],
                    );
                    normalise_into(&meta, o, s, mo);
                }
                let (mean, value) = policy.act(
                    &r.sensor[rows.start * b..rows.end * b],
                    &r.motion[rows.start * m..rows.end * m],
                    &mut carry.state,
                    &carry.starts,
                );
                for i in 0..n {
                    let row = t * n + i;
                    let mu = &mean[i * a..(i + 1) * a];
                    let act = &mut r.actions[row * a..(row + 1) * a];
                    for ((x, &mu), &ls) in act.iter_mut().zip(mu).zip(&log_std) {
                        let z: f32 = StandardNormal.sample(rng);
                        *x = mu + ls.exp() * z;
                    }
                    r.log_probs[row] = gaussian_log_prob(act, mu, &log_std);
                    r.values[row] = value[i];
                }
                let actions = &r.actions[rows.start * a..rows.end * a];
                let results: Vec<_> = envs
                    .par_iter_mut()
                    .zip(raw.par_iter_mut())
                    .enumerate()
                    .map(|(i, (env, obs))| {
                        let tr = env.step_action(&actions[i * a..(i + 1) * a])?;
                        let fin = tr.truncated.then(|| env.final_obs().clone());
                        env.observe(obs)?;
                        Ok::<_, EnvError>((tr, fin))
                    })
                    .collect();
                // Truncated episodes bootstrap from their final observation, valued
                // after the state this step left (before the next step zeroes it).
                let (mut fin_envs, mut fin_s, mut fin_m) = (Vec::new(), Vec::new(), Vec::new());
                for (i, res) in results.into_iter().enumerate() {
                    let (tr, fin) = res?;
                    let row = t * n + i;
                    r.rewards[row] = tr.reward;
                    r.ended[row] = tr.terminated || tr.truncated;
                    carry.starts[i] = r.ended[row];
                    terminal[row] = tr.terminated;
                    if let Some(fin) = fin {
                        let mut s = vec![0.0; b];
                        let mut mo = vec![0.0; m];
                        normalise_into(&meta, &fin, &mut s, &mut mo);
                        fin_envs.push(i);
                        fin_s.extend(s);
                        fin_m.extend(mo);
                    }
                    r.episodes.extend(tr.episode);
                }
                if !fin_envs.is_empty() {
                    let no_starts = vec![false; fin_envs.len()];
                    let v = policy.values(&fin_s, &fin_m, &carry.state, &fin_envs, &no_starts);
                    for (&i, v) in fin_envs.iter().zip(v) {
                        r.next_values[t * n + i] = v;
                    }
                }
                r.mean_reward += r.rewards[rows.clone()]
                    .iter()
                    .map(|&x| f64::from(x))
                    .sum::<f64>()
                    / total as f64;
                if let Some(scale) = scale.as_deref_mut() {
                    scale.apply(&mut r.rewards[rows.clone()], &r.ended[rows.clone()]);
                }
            }
            // Bootstraps: the next row's value, the final observation's on truncation
            // (set above), 0 on termination; after the last step, the value of the
            // current observation.
            let mut last_s = vec![0.0; n * b];
            let mut last_m = vec![0.0; n * m];
            let meta = stats.meta();
            for (i, o) in raw.iter().enumerate() {
                normalise_into(
                    &meta,
                    o,
                    &mut last_s[i * b..(i + 1) * b],
                    &mut last_m[i * m..(i + 1) * m],
                );
            }
            let all: Vec<usize> = (0..n).collect();
            let last_v = policy.values(&last_s, &last_m, &carry.state, &all, &carry.starts);
            for row in 0..total {
                let truncated = r.ended[row] && !terminal[row];
                if truncated {
                    continue;
                }
                r.next_values[row] = if terminal[row] {
                    0.0
                } else if row + n < total {
                    r.values[row + n]
                } else {
                    last_v[row % n]
                };
            }
            Ok(r)
        })
    }
}

/// Float rows as a [rows, len] tensor.
pub fn rows(data: &[f32], len: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(
        TensorData::new(data.to_vec(), [data.len() / len, len]),
        device,
    )
}

/// Floats as a [n] tensor.
pub fn column(data: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(data.to_vec(), [data.len()]), device)
}

/// Rollouts with their advantages and value targets, as one set of rows to draw
/// minibatches from (online rollouts and bag data side by side).
#[derive(Debug, Clone, Default)]
pub struct Batch {
    pub sensor_len: usize,
    pub motion_len: usize,
    pub actions_len: usize,
    pub sensor: Vec<f32>,
    pub motion: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl Batch {
    /// Appends a rollout's rows with their advantages and returns.
    pub fn push(&mut self, r: &Rollout, advantages: &[f32], returns: &[f32]) {
        self.sensor_len = r.sensor_len;
        self.motion_len = r.motion_len;
        self.actions_len = r.actions_len;
        self.sensor.extend_from_slice(&r.sensor);
        self.motion.extend_from_slice(&r.motion);
        self.actions.extend_from_slice(&r.actions);
        self.log_probs.extend_from_slice(&r.log_probs);
        self.values.extend_from_slice(&r.values);
        self.advantages.extend_from_slice(advantages);
        self.returns.extend_from_slice(returns);
    }
}
