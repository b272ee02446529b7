//! The PPO training loop, top to bottom as CleanRL reads: seed, environments, rollout,
//! GAE, epochs x shuffled minibatches, metrics; with checkpoints that resume and the
//! ONNX export of the result.

use crate::config::TaskKind;
use crate::config::{TrainConfig, VALIDATION_SEED_FLOOR};
use crate::demonstrations::pilot_demonstrations;
use crate::distributed::experience::{Experience, Widths};
use crate::distributed::fleet::Fleet;
use crate::env::{EnvError, EpisodeStats, ObstacleEnv, encoder_meta, vectorised};
use crate::import::{self, ImportError};
use crate::lstm_net::{LstmNet, LstmSizes, LstmState, SensorShape};
use crate::net::{MlpSizes, ObstacleNet};
use crate::normalize::{RewardScale, RunningStats};
use crate::offline::{OfflineData, OfflineError, OfflineReport};
use crate::onnx::{ModelInfo, lstm_model, obstacle_model, to_bytes};
use crate::pipeline_env::{self, pipeline_encoder_meta};
use crate::plain_net::PlainNet;
use crate::ppo::{LossConfig, LossInputs, gae, normalise_advantages};
use crate::recurrent::{self, RecurrentPolicy};
use crate::rollout::{Batch, Carry, Environment, ObsStats, Rollout, column, rows};
use crate::update;
use auv_policy::contract::{EncoderMeta, ModelMeta, ObstacleEncoderMeta, Stats};
use auv_sim::{Ending, Scenario};
use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Scenario(#[from] auv_sim::SimError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    Offline(#[from] OfflineError),
    #[error("pilot demonstrations: {0}")]
    Demo(#[from] crate::demonstrations::DemoError),
    #[error("init model {path}: {reason}")]
    Init { path: PathBuf, reason: String },
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("checkpoint {path}: {source}")]
    Checkpoint {
        path: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("{path}: line {line} is not a metrics row")]
    Metrics { path: PathBuf, line: usize },
    #[error("the loss became {0} at iteration {1}: lower the learning rate")]
    Diverged(f32, u64),
    #[error(transparent)]
    Compute(#[from] crate::compute::ComputeError),
    #[error("{0}")]
    Distributed(String),
}

/// A checkpoint file that could not be read or written, with why.
fn checkpoint<E: std::error::Error + Send + Sync + 'static>(
    path: &Path,
) -> impl FnOnce(E) -> TrainError + '_ {
    move |e| TrainError::Checkpoint {
        path: path.to_owned(),
        source: Box::new(e),
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |error| TrainError::Io {
        path: path.to_owned(),
        error,
    }
}

/// One iteration's metrics (a row of metrics.csv).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Metrics {
    pub iteration: u64,
    pub env_steps: u64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub episodes: u64,
    /// Over the last 100 episodes.
    pub mean_return: f64,
    pub success_rate: f64,
    pub collision_rate: f64,
    pub mean_length: f64,
    pub mean_waypoints: f64,
    /// Mean reward per step of this batch (unscaled).
    pub mean_reward: f64,
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    pub learning_rate: f64,
}

const CSV_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,episodes,mean_return,success_rate,collision_rate,mean_length,mean_waypoints,mean_reward,losses/policy,losses/value,losses/entropy,losses/approx_kl,losses/clip_fraction,learning_rate";

impl Metrics {
    fn csv(&self) -> String {
        format!(
            "{},{},{:.1},{:.0},{},{:.3},{:.3},{:.3},{:.1},{:.2},{:.4},{:.5},{:.5},{:.4},{:.5},{:.4},{:.3e}",
            self.iteration,
            self.env_steps,
            self.wall_s,
            self.steps_per_s,
            self.episodes,
            self.mean_return,
            self.success_rate,
            self.collision_rate,
            self.mean_length,
            self.mean_waypoints,
            self.mean_reward,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
            self.learning_rate
        )
    }

    /// Reads the rows of a metrics.csv (for the curve, and on resume).
    pub fn read_csv(path: &Path) -> Result<Vec<Metrics>, TrainError> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let bad = |line: usize| TrainError::Metrics {
            path: path.to_owned(),
            line,
        };
        text.lines()
            .enumerate()
            .skip(1)
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(k, l)| {
                let v: Vec<f64> = l
                    .split(',')
                    .map(|x| x.parse::<f64>().map_err(|_| bad(k + 1)))
                    .collect::<Result<_, _>>()?;
                if v.len() != 17 {
                    return Err(bad(k + 1));
                }
                Ok(Metrics {
                    iteration: v[0] as u64,
                    env_steps: v[1] as u64,
                    wall_s: v[2],
                    steps_per_s: v[3],
                    episodes: v[4] as u64,
                    mean_return: v[5],
                    success_rate: v[6],
                    collision_rate: v[7],
                    mean_length: v[8],
                    mean_waypoints: v[9],
                    mean_reward: v[10],
                    policy_loss: v[11],
                    value_loss: v[12],
                    entropy: v[13],
                    approx_kl: v[14],
                    clip_fraction: v[15],
                    learning_rate: v[16],
                })
            })
            .collect()
    }
}

/// Where training resumes from.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Progress {
    iteration: u64,
    env_steps: u64,
    episodes: u64,
    wall_s: f64,
    stats: ObsStats,
    reward_scale: RewardScale,
    /// The last 100 episodes: how they ended, return, steps. (The sampling
    /// generator is re-derived from the seed and the iteration.)
    recent: Vec<(EndingCode, f64, u32, u32)>,
    /// A distributed run's workers and their seeds.
    #[serde(default)]
    fleet: Fleet,
}

/// An episode ending as checkpoints store it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum EndingCode {
    Done,
    Collision,
    Timeout,
    PipelineLost,
}

impl From<Ending> for EndingCode {
    fn from(e: Ending) -> EndingCode {
        match e {
            Ending::Done => EndingCode::Done,
            Ending::Collision => EndingCode::Collision,
            Ending::Timeout => EndingCode::Timeout,
            Ending::PipelineLost => EndingCode::PipelineLost,
        }
    }
}

/// A training run.
pub struct Trainer {
    pub config: TrainConfig,
    scenario: Scenario,
    device: Device,
    learner: Learner,
    optim: ModuleOptimizer,
    progress: Progress,
    out: PathBuf,
}

/// The network and environments of a task. (One per trainer, so the variants'
/// different sizes cost nothing.)
#[allow(clippy::large_enum_variant)]
enum Learner {
    Obstacle {
        encoder: ObstacleEncoderMeta,
        net: ObstacleNet,
        envs: Vec<ObstacleEnv>,
        offline: Option<Offline>,
    },
    /// An LSTM network: the pipeline task's, or the obstacle task's with memory.
    Recurrent {
        encoder: EncoderMeta,
        net: LstmNet,
        envs: Vec<Box<dyn Environment>>,
        /// The environments' LSTM states and episode starts between rollouts.
        carry: Carry<LstmState>,
    },
}

/// The bags' transitions and their rewards as the trainer scales them.
struct Offline {
    data: OfflineData,
    rewards: Vec<f32>,
}

/// Adam with the config's epsilon (gradients are clipped globally before it).
fn adam(config: &TrainConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(config.ppo.adam_eps as f32)
        .init()
}

/// Files of a run's output folder.
pub mod files {
    pub const CONFIG: &str = "config.yaml";
    pub const METRICS: &str = "metrics.csv";
    pub const MODEL: &str = "model.onnx";
    pub const CHECKPOINT: &str = "checkpoint";
}

/// The obstacle task's network (fresh or from `init`), environments and bags.
fn obstacle_learner(
    config: &TrainConfig,
    scenario: &Scenario,
    base: u64,
    device: &Device,
) -> Result<(Learner, ObsStats), TrainError> {
    let encoder = encoder_meta(scenario, &config.strategies)?;
    let sizes = MlpSizes {
        sensor: encoder.beams,
        motion: encoder.motion_len(),
        hidden: config.network.hidden,
        actions: config.action.names.len(),
    };
    let fresh_stats = ObsStats {
        sensor: RunningStats::new(sizes.sensor),
        // u, v, r are normalised; cos, sin of the heading, the one-hot code and the
        // beacon fix pass through.
        motion: RunningStats::fixed_from(sizes.motion, 3),
        clip: config.ppo.obs_clip as f32,
        observed: None,
    };
    if config.network.recurrent {
        let lstm = LstmSizes {
            sensor: SensorShape::Vector(sizes.sensor),
            motion: sizes.motion,
            lstm: config.network.lstm,
            hidden: sizes.hidden,
            actions: sizes.actions,
        };
        let envs = vectorised(scenario, config, base)?
            .into_iter()
            .map(|e| Box::new(e) as Box<dyn Environment>)
            .collect();
        let (learner, meta) =
            recurrent_learner(EncoderMeta::Obstacle(encoder), lstm, envs, config, device)?;
        return Ok((learner, meta.as_ref().map_or(fresh_stats, frozen_stats)));
    }
    let (net, stats, model) = match &config.init {
        None => (
            ObstacleNet::new(sizes, config.network.init_log_std, config.seed, device),
            fresh_stats,
            None,
        ),
        Some(path) => {
            let (mut net, meta) = import::obstacle_net(path, device)?;
            check_init(path, &meta, &EncoderMeta::Obstacle(encoder.clone()), config)?;
            if config.network.reset_log_std {
                net.reset_log_std(config.network.init_log_std, device);
            }
            (net, frozen_stats(&meta), Some(meta))
        }
    };
    let offline = match (&config.offline, &model) {
        (None, _) => None,
        (Some(o), None) => {
            return Err(TrainError::Init {
                path: o.bags.first().cloned().unwrap_or_default(),
                reason: "offline training needs init: the model that recorded the bags".into(),
            });
        }
        (Some(o), Some(meta)) => {
            let mut data = OfflineData::read_for(&o.bags, meta, false)?;
            if o.pilot_episodes > 0 {
                let demos = pilot_demonstrations(scenario, config, meta, o.pilot_episodes, base)?;
                data.append(demos);
            }
            if !o.behaviour_cloning && data.deterministic() {
                return Err(TrainError::Init {
                    path: o.bags[0].clone(),
                    reason: "every log-probability is 0: the bags were recorded in \
                                 policy_node's deterministic mode or have no policy/step \
                                 (decisions rebuilt from sensors and commands), and PPO \
                                 needs the stochastic mode's; use offline.behaviour_cloning"
                        .into(),
                });
            }
            let mut rewards = data.rewards.clone();
            if config.ppo.norm_reward {
                let ended = data.ended();
                let mut scale = RewardScale::new(1, config.ppo.gamma, 10.0);
                for (r, e) in rewards.chunks_mut(1).zip(ended.chunks(1)) {
                    scale.apply(r, e);
                }
            }
            Some(Offline { data, rewards })
        }
    };
    let envs = vectorised(scenario, config, base)?;
    Ok((
        Learner::Obstacle {
            encoder,
            net,
            envs,
            offline,
        },
        stats,
    ))
}

/// The config's scenario as training flies it: with the config's vehicle
/// randomisation and navigation noise where it sets them.
pub(crate) fn training_scenario(config: &TrainConfig) -> Result<Scenario, TrainError> {
    let mut scenario = Scenario::load(&config.scenario)?;
    if let Some(v) = &config.vehicle_randomization {
        scenario.spec.vehicle_randomization = v.clone();
    }
    if let Some(n) = config.navigation {
        scenario.spec.navigation_noise = n;
    }
    Ok(scenario)
}

/// Inits train on with the normalisation they were trained with.
pub(crate) fn frozen_stats(meta: &ModelMeta) -> ObsStats {
    let n = &meta.normalization;
    ObsStats {
        sensor: RunningStats::frozen(&n.sensor),
        motion: RunningStats::frozen(&n.motion),
        clip: n.clip,
        observed: None,
    }
}

/// Whether `init` is `wanted` but for the centre-line input, which `wanted` adds: a
/// frame-only pipeline model that a run with the input starts from (its motion
/// encoder widened by [`LstmNet::widen_motion`]).
fn adds_centre_line(init: &EncoderMeta, wanted: &EncoderMeta) -> bool {
    match (init, wanted) {
        (EncoderMeta::Pipeline(i), EncoderMeta::Pipeline(w)) => {
            i.centre_line.is_none()
                && w.centre_line.is_some()
                && *i
                    == auv_policy::contract::PipelineEncoderMeta {
                        centre_line: None,
                        ..w.clone()
                    }
        }
        _ => false,
    }
}

/// Appends `extra` elements that normalisation passes through (mean 0, std 1) to
/// the statistics of `len` elements.
fn pass_through(stats: &mut Stats, len: usize, extra: usize) {
    for v in [&mut stats.mean, &mut stats.std] {
        if v.len() == 1 {
            *v = vec![v[0]; len];
        }
    }
    stats.mean.extend(std::iter::repeat_n(0.0, extra));
    stats.std.extend(std::iter::repeat_n(1.0, extra));
}

/// The init model's encoder (but for a centre-line input the config adds) and action
/// mapping must be the config's.
pub(crate) fn check_init(
    path: &Path,
    meta: &ModelMeta,
    wanted: &EncoderMeta,
    config: &TrainConfig,
) -> Result<(), TrainError> {
    let mismatch = |what: &str, model: String, config: String| TrainError::Init {
        path: path.to_owned(),
        reason: format!("its {what} ({model}) differs from the config's ({config})"),
    };
    if meta.encoder != *wanted && !adds_centre_line(&meta.encoder, wanted) {
        return Err(mismatch(
            "encoder",
            meta.encoder.to_string(),
            format!("{wanted}; from the scenario and strategies"),
        ));
    }
    if meta.action != config.action {
        return Err(mismatch(
            "action mapping",
            meta.action.to_string(),
            config.action.to_string(),
        ));
    }
    Ok(())
}

/// An LSTM network of `sizes` over `envs`: fresh, or the config's init model (and
/// its contract) when it names one.
fn recurrent_learner(
    encoder: EncoderMeta,
    sizes: LstmSizes,
    envs: Vec<Box<dyn Environment>>,
    config: &TrainConfig,
    device: &Device,
) -> Result<(Learner, Option<ModelMeta>), TrainError> {
    let (net, meta) = match &config.init {
        None => (
            LstmNet::new(sizes, config.network.init_log_std, config.seed, device),
            None,
        ),
        Some(path) => {
            let (mut net, mut meta) = import::lstm_net(path, device)?;
            check_init(path, &meta, &encoder, config)?;
            if adds_centre_line(&meta.encoder, &encoder) {
                let extra = auv_policy::centre_input::CENTRE_LINE_INPUTS;
                net.widen_motion(extra, device);
                let len = meta.motion_len();
                pass_through(&mut meta.normalization.motion, len, extra);
                meta.encoder = encoder.clone();
            }
            let found = net.sizes();
            if found != sizes {
                return Err(TrainError::Init {
                    path: path.clone(),
                    reason: format!(
                        "its LSTM state of {} and hidden width {} differ from the config's \
                         network.lstm {} and network.hidden {}",
                        found.lstm, found.hidden, sizes.lstm, sizes.hidden
                    ),
                });
            }
            if config.network.reset_log_std {
                net.reset_log_std(config.network.init_log_std, device);
            }
            (net, Some(meta))
        }
    };
    let carry = Carry {
        state: LstmState::zeros(envs.len(), sizes.lstm, &device.clone().inner()),
        starts: vec![true; envs.len()],
    };
    let learner = Learner::Recurrent {
        encoder,
        net,
        envs,
        carry,
    };
    Ok((learner, meta))
}

/// The pipeline task's fresh network and environments.
fn pipeline_learner(
    config: &TrainConfig,
    scenario: &Scenario,
    base: u64,
    device: &Device,
) -> Result<(Learner, ObsStats), TrainError> {
    let encoder = pipeline_encoder_meta(&config.extractor, config.centre_line_input);
    let sizes = LstmSizes {
        sensor: SensorShape::Frame {
            width: encoder.width,
            height: encoder.height,
        },
        motion: encoder.motion_len(),
        lstm: config.network.lstm,
        hidden: config.network.hidden,
        actions: config.action.names.len(),
    };
    let envs = pipeline_env::vectorised(scenario, config, base)?
        .into_iter()
        .map(|e| Box::new(e) as Box<dyn Environment>)
        .collect();
    let fresh_stats = pipeline_env::obs_stats(&encoder, config.ppo.obs_clip as f32);
    let (learner, meta) =
        recurrent_learner(EncoderMeta::Pipeline(encoder), sizes, envs, config, device)?;
    Ok((learner, meta.as_ref().map_or(fresh_stats, frozen_stats)))
}

impl Trainer {
    /// A new run writing into `out` (created; its metrics.csv is started afresh).
    pub fn new(config: TrainConfig, out: &Path) -> Result<Trainer, TrainError> {
        std::fs::create_dir_all(out).map_err(io(out))?;
        let yaml = serde_yaml_ng::to_string(&config).expect("config serialises");
        let cfg_path = out.join(files::CONFIG);
        std::fs::write(&cfg_path, yaml).map_err(io(&cfg_path))?;
        let metrics = out.join(files::METRICS);
        std::fs::write(&metrics, format!("{CSV_HEADER}\n")).map_err(io(&metrics))?;
        Trainer::build(config, out)
    }

    /// The trainer of `config` at its start, writing into `out` (no files touched).
    fn build(config: TrainConfig, out: &Path) -> Result<Trainer, TrainError> {
        let scenario = training_scenario(&config)?;
        let device = config.device.device()?;
        // Training seeds: env i's episode k is seed * 2^20 + k * envs + i, below the
        // validation seeds (2^39).
        let base = (config.seed % (1 << 19)) << 20;
        debug_assert!(base + (1 << 20) <= VALIDATION_SEED_FLOOR);
        let (learner, stats) = match config.task {
            TaskKind::Obstacle => obstacle_learner(&config, &scenario, base, &device)?,
            TaskKind::Pipeline => pipeline_learner(&config, &scenario, base, &device)?,
        };
        let optim = adam(&config);
        let progress = Progress {
            iteration: 0,
            env_steps: 0,
            episodes: 0,
            wall_s: 0.0,
            stats,
            reward_scale: RewardScale::new(config.ppo.envs, config.ppo.gamma, 10.0),
            recent: Vec::new(),
            fleet: Fleet::default(),
        };
        Ok(Trainer {
            config,
            scenario,
            device,
            learner,
            optim,
            progress,
            out: out.to_owned(),
        })
    }

    /// What the bags of an offline run hold, checked against the starting network.
    pub fn offline_report(&self) -> Option<OfflineReport> {
        let Learner::Obstacle {
            net,
            offline: Some(o),
            ..
        } = &self.learner
        else {
            return None;
        };
        Some(OfflineReport::of(&o.data, &PlainNet::of(&net.valid())))
    }

    /// Resumes the run in `out` from its last checkpoint, with its own config.
    pub fn resume(out: &Path) -> Result<Trainer, TrainError> {
        let cfg_path = out.join(files::CONFIG);
        let config = crate::config::TrainConfig::load(&cfg_path).map_err(checkpoint(&cfg_path))?;
        let mut t = Trainer::build(config, out)?;
        let dir = out.join(files::CHECKPOINT);
        let state_path = dir.join("progress.json");
        let text = std::fs::read_to_string(&state_path).map_err(io(&state_path))?;
        t.progress = serde_json::from_str(&text).map_err(checkpoint(&state_path))?;
        let net_path = dir.join("net.bpk");
        let bad_net = |e| checkpoint(&net_path)(e);
        // Environments continue on fresh episodes past those already used.
        let first = t.progress.episodes + 1;
        match &mut t.learner {
            Learner::Obstacle { net, envs, .. } => {
                *net = net.clone().try_load_file(&net_path).map_err(bad_net)?;
                for env in envs {
                    env.start_at_episode(first)?;
                }
            }
            Learner::Recurrent { net, envs, .. } => {
                *net = net.clone().try_load_file(&net_path).map_err(bad_net)?;
                for env in envs {
                    env.start_at_episode(first)?;
                }
            }
        }
        let optim_path = dir.join("optim.bpk");
        t.optim = adam(&t.config)
            .load(&optim_path)
            .map_err(checkpoint(&optim_path))?;
        Ok(t)
    }

    pub fn out_dir(&self) -> &Path {
        &self.out
    }

    pub fn done(&self) -> bool {
        self.progress.iteration >= self.config.iterations()
    }

    /// This iteration's sampling generator, learning rate and loss settings.
    fn schedule(&self) -> (Pcg64Mcg, f64, LossConfig) {
        let c = &self.config;
        let p = &c.ppo;
        let iteration = self.progress.iteration;
        let rng = Pcg64Mcg::seed_from_u64(c.seed ^ (iteration.wrapping_mul(0x9E37_79B9_7F4A_7C15)));
        let frac = iteration as f64 / c.iterations() as f64;
        let lr = if p.lr_decay {
            p.learning_rate * (1.0 - frac)
        } else {
            p.learning_rate
        };
        let loss_config = LossConfig {
            clip: p.clip as f32,
            value_coef: p.value_coef as f32,
            entropy_coef: p.entropy_coef as f32,
            cloning: c.offline.as_ref().is_some_and(|o| o.behaviour_cloning),
        };
        (rng, lr, loss_config)
    }

    /// Collects one rollout and updates the network on it.
    pub fn iterate(&mut self) -> Result<Metrics, TrainError> {
        let start = Instant::now();
        let c = self.config.clone();
        let p = &c.ppo;
        let iteration = self.progress.iteration;
        let (mut rng, lr, loss_config) = self.schedule();
        let inner_device = self.device.clone().inner();
        let scale = p.norm_reward.then_some(&mut self.progress.reward_scale);
        let stats = &mut self.progress.stats;
        let d = &self.device;
        let (parts, sums) = match &mut self.learner {
            Learner::Obstacle {
                net, envs, offline, ..
            } => {
                let policy = PlainNet::of(&net.valid());
                let mut parts: Vec<Rollout> = Vec::new();
                if c.online() {
                    parts.push(Rollout::collect(
                        envs,
                        p.steps_per_env,
                        p.steps_per_env,
                        &policy,
                        &mut Carry {
                            state: (),
                            starts: vec![false; p.envs],
                        },
                        stats,
                        scale,
                        &mut rng,
                    )?);
                }
                if let Some(o) = offline {
                    parts.push(o.data.rollout(&policy, &o.rewards));
                }
                let (next, sums) = update_rows(
                    net.clone(),
                    &mut self.optim,
                    &parts,
                    &c,
                    loss_config,
                    lr,
                    &mut rng,
                    d,
                )
                .map_err(|total| TrainError::Diverged(total, iteration))?;
                *net = next;
                (parts, sums)
            }
            Learner::Recurrent {
                net, envs, carry, ..
            } => {
                let inner = net.valid();
                let policy = RecurrentPolicy {
                    net: &inner,
                    device: &inner_device,
                };
                let r = Rollout::collect(
                    envs,
                    p.steps_per_env,
                    p.sequence,
                    &policy,
                    carry,
                    stats,
                    scale,
                    &mut rng,
                )?;
                let (adv, ret) = advantages(&r, &c);
                let (next, sums) = recurrent::update(
                    net.clone(),
                    &mut self.optim,
                    &r,
                    (&adv, &ret),
                    &recurrent::UpdateConfig {
                        epochs: p.epochs,
                        sequences_per_minibatch: p.minibatch / p.sequence,
                        loss: loss_config,
                        lr,
                        max_grad_norm: p.max_grad_norm,
                        norm_adv: p.norm_adv,
                    },
                    &mut rng,
                    d,
                )
                .map_err(|total| TrainError::Diverged(total, iteration))?;
                *net = next;
                (vec![r], sums)
            }
        };
        let online_steps = match c.online() {
            true => parts[0].log_probs.len(),
            false => 0,
        };
        let episodes: &[EpisodeStats] = match c.online() {
            true => &parts[0].episodes,
            false => &[],
        };
        self.record(
            start,
            online_steps,
            episodes,
            parts[0].mean_reward,
            sums,
            lr,
        )
    }

    /// The learner's update in a distributed run: one PPO update of the feed-forward
    /// obstacle network on rollout workers' batches, whose observation moments are
    /// folded into the normalisation first. Each row's probability ratio is taken
    /// against the log-probability its worker recorded, so a batch of an older model
    /// version is corrected as the offline path corrects a bag (the caller bounds how
    /// old a batch may be).
    pub fn learn(&mut self, batches: Vec<Experience>) -> Result<Metrics, TrainError> {
        let start = Instant::now();
        let iteration = self.progress.iteration;
        let (mut rng, lr, loss_config) = self.schedule();
        let Learner::Obstacle {
            net, offline: None, ..
        } = &mut self.learner
        else {
            return Err(TrainError::Distributed(
                "a distributed run trains the obstacle task's feed-forward network, \
                 without bags"
                    .into(),
            ));
        };
        let stats = &mut self.progress.stats;
        for b in &batches {
            stats
                .sensor
                .merge(b.sensor_seen.count, &b.sensor_seen.mean, &b.sensor_seen.var);
            stats
                .motion
                .merge(b.motion_seen.count, &b.motion_seen.mean, &b.motion_seen.var);
        }
        let parts: Vec<Rollout> = batches.into_iter().map(|b| b.rollout).collect();
        let (next, sums) = update_rows(
            net.clone(),
            &mut self.optim,
            &parts,
            &self.config,
            loss_config,
            lr,
            &mut rng,
            &self.device,
        )
        .map_err(|total| TrainError::Diverged(total, iteration))?;
        *net = next;
        let steps: usize = parts.iter().map(|r| r.log_probs.len()).sum();
        let reward: f64 = parts
            .iter()
            .map(|r| r.mean_reward * r.log_probs.len() as f64)
            .sum();
        let episodes: Vec<EpisodeStats> = parts.iter().flat_map(|r| r.episodes.clone()).collect();
        self.record(
            start,
            steps,
            &episodes,
            reward / steps.max(1) as f64,
            sums,
            lr,
        )
    }

    /// Counts an update's steps and episodes into the progress, and appends its
    /// metrics row.
    fn record(
        &mut self,
        start: Instant,
        online_steps: usize,
        episodes: &[EpisodeStats],
        mean_reward: f64,
        sums: [f64; 5],
        lr: f64,
    ) -> Result<Metrics, TrainError> {
        let pr = &mut self.progress;
        pr.iteration += 1;
        pr.env_steps += online_steps as u64;
        pr.episodes += episodes.len() as u64;
        pr.recent.extend(
            episodes
                .iter()
                .map(|e: &EpisodeStats| (e.ending.into(), e.return_, e.steps, e.waypoints_reached)),
        );
        let keep = pr.recent.len().saturating_sub(100);
        pr.recent.drain(..keep);
        let elapsed = start.elapsed().as_secs_f64();
        pr.wall_s += elapsed;
        let recent = &pr.recent;
        let k = recent.len().max(1) as f64;
        let rate = |e: Ending| recent.iter().filter(|r| r.0 == e.into()).count() as f64 / k;
        let m = Metrics {
            iteration: pr.iteration,
            env_steps: pr.env_steps,
            wall_s: pr.wall_s,
            steps_per_s: online_steps as f64 / elapsed,
            episodes: pr.episodes,
            mean_return: recent.iter().map(|r| r.1).sum::<f64>() / k,
            success_rate: rate(Ending::Done),
            collision_rate: rate(Ending::Collision),
            mean_length: recent.iter().map(|r| f64::from(r.2)).sum::<f64>() / k,
            mean_waypoints: recent.iter().map(|r| f64::from(r.3)).sum::<f64>() / k,
            mean_reward,
            policy_loss: sums[0],
            value_loss: sums[1],
            entropy: sums[2],
            approx_kl: sums[3],
            clip_fraction: sums[4],
            learning_rate: lr,
        };
        let path = self.out.join(files::METRICS);
        let mut csv = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        use std::io::Write;
        writeln!(csv, "{}", m.csv()).map_err(io(&path))?;
        Ok(m)
    }

    /// Writes the checkpoint the run resumes from.
    pub fn checkpoint(&self) -> Result<(), TrainError> {
        let dir = self.out.join(files::CHECKPOINT);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let net_path = dir.join("net.bpk");
        match &self.learner {
            Learner::Obstacle { net, .. } => net.clone().save_file(&net_path),
            Learner::Recurrent { net, .. } => net.clone().save_file(&net_path),
        }
        .map_err(checkpoint(&net_path))?;
        let optim_path = dir.join("optim.bpk");
        self.optim
            .save(&optim_path)
            .map_err(checkpoint(&optim_path))?;
        let state = dir.join("progress.json");
        let json = serde_json::to_string(&self.progress).expect("progress serialises");
        std::fs::write(&state, json).map_err(io(&state))
    }

    /// The ONNX file of the current network and statistics, as bytes.
    pub fn model_bytes(&self) -> Vec<u8> {
        let version = &self.config.model_version;
        let normalization = &self.progress.stats.meta();
        let action = &self.config.action;
        let info = |encoder: EncoderMeta| ModelInfo {
            version,
            encoder,
            normalization,
            action,
        };
        let model = match &self.learner {
            Learner::Obstacle { encoder, net, .. } => {
                obstacle_model(&net.valid(), &info(EncoderMeta::Obstacle(encoder.clone())))
            }
            Learner::Recurrent { encoder, net, .. } => {
                lstm_model(&net.valid(), &info(encoder.clone()))
            }
        };
        to_bytes(&model)
    }

    /// The ONNX model of the current network and statistics.
    pub fn export(&self, path: &Path) -> Result<(), TrainError> {
        std::fs::write(path, self.model_bytes()).map_err(io(path))
    }

    /// The version a distributed run gives the current network: 1 before the first
    /// update, one more after each.
    pub fn model_version(&self) -> u64 {
        self.progress.iteration + 1
    }

    /// A distributed run's workers (part of the checkpoint).
    pub fn fleet(&self) -> &Fleet {
        &self.progress.fleet
    }

    pub fn fleet_mut(&mut self) -> &mut Fleet {
        &mut self.progress.fleet
    }

    /// The input and action widths of a feed-forward obstacle network, the one kind
    /// a distributed run trains.
    pub fn widths(&self) -> Option<Widths> {
        match &self.learner {
            Learner::Obstacle { net, .. } => {
                let [sensor, _] = net.sensor_encoder.weight.dims();
                let [motion, _] = net.motion_encoder.weight.dims();
                Some(Widths {
                    sensor,
                    motion,
                    actions: self.config.action.names.len(),
                })
            }
            Learner::Recurrent { .. } => None,
        }
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The obstacle task's feed-forward network (for tests comparing it with its
    /// export).
    pub fn obstacle_net(&self) -> Option<&ObstacleNet> {
        match &self.learner {
            Learner::Obstacle { net, .. } => Some(net),
            Learner::Recurrent { .. } => None,
        }
    }

    /// The LSTM network (for tests comparing it with its export).
    pub fn lstm_net(&self) -> Option<&LstmNet> {
        match &self.learner {
            Learner::Recurrent { net, .. } => Some(net),
            Learner::Obstacle { .. } => None,
        }
    }
}

/// Advantages and value targets of a rollout (GAE with the config's gamma, lambda).
fn advantages(r: &Rollout, c: &TrainConfig) -> (Vec<f32>, Vec<f32>) {
    gae(
        &r.rewards,
        &r.values,
        &r.next_values,
        &r.ended,
        r.envs,
        c.ppo.gamma as f32,
        c.ppo.gae_lambda as f32,
    )
}

/// `epochs` passes of shuffled row minibatches over the rollouts (online and bags
/// side by side); returns the network and the mean loss parts, or the non-finite
/// loss that stopped it.
#[allow(clippy::too_many_arguments)]
fn update_rows(
    mut net: ObstacleNet,
    optim: &mut ModuleOptimizer,
    parts: &[Rollout],
    c: &TrainConfig,
    loss_config: LossConfig,
    lr: f64,
    rng: &mut Pcg64Mcg,
    d: &Device,
) -> Result<(ObstacleNet, [f64; 5]), f32> {
    let p = &c.ppo;
    let mut all = Batch::default();
    for r in parts {
        let (adv, ret) = advantages(r, c);
        all.push(r, &adv, &ret);
    }
    let all_s = rows(&all.sensor, all.sensor_len, d);
    let all_m = rows(&all.motion, all.motion_len, d);
    let all_a = rows(&all.actions, all.actions_len, d);
    let all_lp = column(&all.log_probs, d);
    let all_v = column(&all.values, d);
    let all_ret = column(&all.returns, d);
    let adv = &all.advantages;
    let mut order: Vec<usize> = (0..all.log_probs.len()).collect();
    let mut sums = [0.0f64; 5];
    let mut count = 0.0;
    for _ in 0..p.epochs {
        order.shuffle(rng);
        for mb in order.chunks(p.minibatch) {
            let idx = Tensor::<1, Int>::from_data(
                TensorData::new(mb.iter().map(|&i| i as i64).collect(), [mb.len()]),
                d,
            );
            let mut mb_adv: Vec<f32> = mb.iter().map(|&i| adv[i]).collect();
            if p.norm_adv {
                normalise_advantages(&mut mb_adv);
            }
            let (next, parts) = update::step(
                net,
                optim,
                update::Minibatch {
                    sensor: all_s.clone().select(0, idx.clone()),
                    motion: all_m.clone().select(0, idx.clone()),
                    loss: LossInputs {
                        actions: all_a.clone().select(0, idx.clone()),
                        old_log_prob: all_lp.clone().select(0, idx.clone()),
                        advantages: column(&mb_adv, d),
                        returns: all_ret.clone().select(0, idx.clone()),
                        old_values: all_v.clone().select(0, idx),
                    },
                },
                loss_config,
                lr,
                p.max_grad_norm,
            )?;
            net = next;
            for (s, t) in sums.iter_mut().zip(parts) {
                *s += f64::from(t);
            }
            count += 1.0;
        }
    }
    Ok((net, sums.map(|s| s / f64::max(count, 1.0))))
}
