//! The training configuration (one YAML file): the task and its scenario, PPO's
//! hyperparameters (defaults from the paper authors' code), the network, the action
//! mapping, the reward weights and the ablation switches. Sizes derived from it
//! (batch, minibatches, iterations) are computed once, here.

use auv_policy::contract::ActionMeta;
use auv_reward::ExtractorParams;
use auv_reward::reward::obstacle::ObstacleRewardParams;
use auv_reward::reward::pipeline::PipelineRewardParams;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A configuration that cannot be trained with.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read {path}: {error}")]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("{path}: {error}")]
    Yaml {
        path: PathBuf,
        #[source]
        error: serde_yaml_ng::Error,
    },
    #[error("{field} = {value}: {requirement}")]
    Invalid {
        field: &'static str,
        value: String,
        requirement: &'static str,
    },
}

/// Which of the paper's tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    Obstacle,
    /// Pipeline following from the camera with the CNN-LSTM (recurrent PPO).
    Pipeline,
}

/// PPO's hyperparameters (paper eq. 2-4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Environments stepped in parallel.
    pub envs: usize,
    /// Steps per environment per batch (the authors' 256).
    pub steps_per_env: usize,
    /// Environment steps in all.
    pub total_steps: u64,
    pub epochs: usize,
    pub minibatch: usize,
    /// Adam's learning rate at the start; it decays linearly to 0 when `lr_decay`.
    pub learning_rate: f64,
    pub lr_decay: bool,
    pub adam_eps: f64,
    pub gamma: f64,
    pub gae_lambda: f64,
    /// epsilon of the clipped surrogate (eq. 2), also the value clip.
    pub clip: f64,
    /// c1 of eq. 4.
    pub value_coef: f64,
    /// c2 of eq. 4.
    pub entropy_coef: f64,
    /// Global gradient-norm limit.
    pub max_grad_norm: f64,
    /// Normalised observations are clipped to +/- this.
    pub obs_clip: f64,
    /// Advantages normalised per minibatch.
    pub norm_adv: bool,
    /// Rewards divided by the running std of the discounted return (clipped to
    /// +/- 10), as the authors' VecNormalize.
    pub norm_reward: bool,
    /// Recurrent policies: steps per sequence of truncated backpropagation through
    /// time; divides `steps_per_env` and `minibatch`.
    pub sequence: usize,
}

impl Default for PpoConfig {
    fn default() -> PpoConfig {
        PpoConfig {
            envs: 16,
            steps_per_env: 256,
            total_steps: 2_000_000,
            epochs: 4,
            minibatch: 64,
            learning_rate: 1e-3,
            lr_decay: true,
            adam_eps: 1e-5,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.2,
            value_coef: 0.5,
            entropy_coef: 0.01,
            max_grad_norm: 0.5,
            obs_clip: 5.0,
            norm_adv: true,
            norm_reward: true,
            sequence: 8,
        }
    }
}

/// The actor-critic's sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkConfig {
    /// Width of each encoder and of the policy and value heads' hidden layers.
    pub hidden: usize,
    /// The Gaussian's state-independent log standard deviation at the start.
    pub init_log_std: f64,
    /// With `init` (in the config or `--init`): start the log standard deviation
    /// afresh at `init_log_std` instead of the model's (fresh weights start there
    /// anyway). A behaviour clone's shrinks to almost nothing (e^-5), and PPO's
    /// ratio against it then clips nearly every sample.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reset_log_std: bool,
    /// LSTM state size of a recurrent network (the authors' code: 64).
    pub lstm: usize,
    /// The obstacle network carries an LSTM after its sonar encoder, as the pipeline
    /// network always does: memory of obstacles the five beams no longer see.
    pub recurrent: bool,
}

impl Default for NetworkConfig {
    fn default() -> NetworkConfig {
        NetworkConfig {
            hidden: 64,
            init_log_std: -0.5,
            reset_log_std: false,
            lstm: 64,
            recurrent: false,
        }
    }
}

/// The paper's two strategies for the obstacle task, switchable for its ablations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Strategies {
    /// The one-hot code of the current waypoint in the motion input (off: no code).
    pub one_hot_target: bool,
    /// The multi-objective shaped reward (off: arrival bonus and collision penalty only).
    pub shaped_reward: bool,
    /// Beyond the paper: the beacon fix (range and bearing to the current waypoint)
    /// in the motion input, for policies that must work in places they never saw.
    pub beacon: bool,
    /// With the beacon: the onboard planner's heading error in the motion input (the
    /// shortest path round the echoes heard, to where the fixes put the waypoint; see
    /// `auv_policy::planner`).
    pub planner: bool,
}

impl Default for Strategies {
    fn default() -> Strategies {
        Strategies {
            one_hot_target: true,
            shaped_reward: true,
            beacon: false,
            planner: false,
        }
    }
}

/// Held-out evaluation run at the end of training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    pub episodes: usize,
    /// First episode seed; training never uses seeds at or above [`EVAL_SEED_FLOOR`].
    pub seed: u64,
}

/// Training episode seeds stay below this, evaluation seeds at or above it.
pub const EVAL_SEED_FLOOR: u64 = 1 << 40;

/// Seeds from here up to [`EVAL_SEED_FLOOR`] are validation seeds (constants and
/// models are chosen on them); training (its own episodes, `seed * 2^20 + k`, and
/// recorded bags) stays below.
pub const VALIDATION_SEED_FLOOR: u64 = 1 << 39;

impl Default for EvalConfig {
    fn default() -> EvalConfig {
        EvalConfig {
            episodes: 100,
            seed: EVAL_SEED_FLOOR,
        }
    }
}

/// Training from recorded bags (see [`crate::offline`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OfflineConfig {
    /// Bag directories (or .mcap files), relative to the config file; recorded with
    /// the `init` model or one with the same observation normalisation.
    pub bags: Vec<PathBuf>,
    /// Updates over all of the bags' transitions (each `ppo.epochs` passes).
    pub iterations: u64,
    /// Also collect `ppo.envs x ppo.steps_per_env` online steps each iteration and
    /// update on both together.
    #[serde(default)]
    pub online: bool,
    /// Fit the recorded actions by maximum likelihood (demonstrations from any
    /// controller, deterministic runs included) instead of PPO's clipped surrogate.
    #[serde(default)]
    pub behaviour_cloning: bool,
    /// Also this many demonstrations of the onboard pilot (`ppo_train eval
    /// --map-pilot --pilot-sight onboard`), flown in-process on training seeds after
    /// the bags' (obstacle task; the model's actions must be the pilot's).
    #[serde(default)]
    pub pilot_episodes: u64,
}

/// A training configuration file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub task: TaskKind,
    /// Scenario file, relative to this file.
    pub scenario: PathBuf,
    /// Seeds the network's initial weights, the sampling and the episodes.
    pub seed: u64,
    /// Reported in the model as `auv.model_version`.
    #[serde(default = "default_version")]
    pub model_version: String,
    #[serde(default)]
    pub ppo: PpoConfig,
    #[serde(default)]
    pub network: NetworkConfig,
    /// Actions and the thruster mapping the model carries.
    pub action: ActionMeta,
    /// The obstacle task's reward weights (eq. 5-6).
    #[serde(default)]
    pub reward: ObstacleRewardParams,
    /// The pipeline task's reward (eq. 7): the lost-pipe penalty and patience.
    #[serde(default)]
    pub pipeline_reward: PipelineRewardParams,
    /// The pipeline task's centre-line extraction, reward_node's `extractor`
    /// section (default: reward_node's default).
    #[serde(default)]
    pub extractor: ExtractorParams,
    /// The pipeline task's training episodes end after this many camera frames in a
    /// row without a centre line (default: the reward's `lost_frames`, when
    /// PIPELINE_LOST fires). Longer lets the policy learn to find a pipe it lost, as
    /// it must on a dive, where nothing ends on a loss (nor does the evaluation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_after_unseen_frames: Option<u32>,
    /// The pipeline model also takes the pipe's centre line, found in each frame by
    /// the `extractor` above, as inputs beside the frame (`auv_policy::centre_input`;
    /// default false: the frame alone, as the paper's).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub centre_line_input: bool,
    #[serde(default)]
    pub strategies: Strategies,
    #[serde(default)]
    pub eval: EvalConfig,
    /// Domain randomisation of the vehicle's added mass, damping, thrust and
    /// propeller lag in training episodes, in place of the scenario's own
    /// `vehicle_randomization` (the held-out evaluation flies the scenario as written;
    /// `ppo_train eval --perturb-vehicle F` flies it perturbed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_randomization: Option<auv_sim::perturb::VehicleRandomization>,
    /// Navigation sensors in training episodes, in place of the scenario's
    /// `navigation_noise` (a first stage on the exact state; the held-out evaluation
    /// flies the scenario as written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub navigation: Option<auv_sim::navigation::NavigationNoise>,
    /// Start from this model (relative to the config file) instead of fresh weights:
    /// its weights, and its observation normalisation, which then stays fixed (the
    /// observations it recorded are normalised with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offline: Option<OfflineConfig>,
    /// Where the network is updated and sampled: `cpu` (the default), or a GPU in a
    /// build with its feature: `vulkan[:N]` or `cuda[:N]` ([`crate::compute`]).
    #[serde(default)]
    pub device: crate::compute::Compute,
}

fn default_version() -> String {
    "trained".into()
}

fn invalid(field: &'static str, value: impl ToString, requirement: &'static str) -> ConfigError {
    ConfigError::Invalid {
        field,
        value: value.to_string(),
        requirement,
    }
}

impl TrainConfig {
    /// The pipeline task's reward as this config sets it.
    pub fn pipeline_setup(&self) -> crate::pipeline_env::PipelineRewardSetup {
        crate::pipeline_env::PipelineRewardSetup {
            extractor: self.extractor.clone(),
            reward: self.pipeline_reward.clone(),
        }
    }

    /// Reads, resolves the scenario path against the file's folder, and validates.
    pub fn load(path: &Path) -> Result<TrainConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Io {
            path: path.to_owned(),
            error,
        })?;
        let mut config: TrainConfig =
            serde_yaml_ng::from_str(&text).map_err(|error| ConfigError::Yaml {
                path: path.to_owned(),
                error,
            })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        // Absolute, so the copy in a run's folder (read on --resume) still points at
        // them.
        let resolve = |p: &mut PathBuf| {
            if p.is_relative() {
                let joined = dir.join(&*p);
                *p = std::fs::canonicalize(&joined).unwrap_or(joined);
            }
        };
        resolve(&mut config.scenario);
        config.init.iter_mut().for_each(resolve);
        if let Some(o) = &mut config.offline {
            o.bags.iter_mut().for_each(resolve);
        }
        config.validate()?;
        Ok(config)
    }

    /// Every size positive and every rate in range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = &self.ppo;
        let positive = [
            ("ppo.envs", p.envs),
            ("ppo.steps_per_env", p.steps_per_env),
            ("ppo.epochs", p.epochs),
            ("ppo.minibatch", p.minibatch),
            ("network.hidden", self.network.hidden),
            ("network.lstm", self.network.lstm),
            ("ppo.sequence", p.sequence),
            ("eval.episodes", self.eval.episodes),
        ];
        for (field, v) in positive {
            if v == 0 {
                return Err(invalid(field, v, "must be at least 1"));
            }
        }
        if p.minibatch > self.batch() {
            return Err(invalid(
                "ppo.minibatch",
                p.minibatch,
                "must not exceed envs x steps_per_env",
            ));
        }
        let unit = [
            ("ppo.gamma", p.gamma),
            ("ppo.gae_lambda", p.gae_lambda),
            ("ppo.clip", p.clip),
        ];
        for (field, v) in unit {
            if !(v > 0.0 && v <= 1.0) {
                return Err(invalid(field, v, "must be in (0, 1]"));
            }
        }
        let positive = [
            ("ppo.learning_rate", p.learning_rate),
            ("ppo.adam_eps", p.adam_eps),
            ("ppo.max_grad_norm", p.max_grad_norm),
            ("ppo.obs_clip", p.obs_clip),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, v, "must be finite and above 0"));
            }
        }
        let non_negative = [
            ("ppo.value_coef", p.value_coef),
            ("ppo.entropy_coef", p.entropy_coef),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(field, v, "must be finite and at least 0"));
            }
        }
        if !self.network.init_log_std.is_finite() {
            return Err(invalid(
                "network.init_log_std",
                self.network.init_log_std,
                "must be finite",
            ));
        }
        let a = &self.action;
        if a.names.is_empty() {
            return Err(invalid("action.names", "[]", "needs at least one action"));
        }
        if a.thrusters.len() != auv_policy::contract::THRUSTERS
            || a.thrusters.iter().any(|row| row.len() != a.names.len())
        {
            return Err(invalid(
                "action.thrusters",
                format!("{:?}", a.thrusters),
                "needs one row per thruster (5) and one column per action",
            ));
        }
        if self.eval.seed < EVAL_SEED_FLOOR {
            return Err(invalid(
                "eval.seed",
                self.eval.seed,
                "must be at least 2^40 (training seeds stay below)",
            ));
        }
        if self.recurrent() {
            if !p.steps_per_env.is_multiple_of(p.sequence)
                || !p.minibatch.is_multiple_of(p.sequence)
            {
                return Err(invalid(
                    "ppo.sequence",
                    p.sequence,
                    "must divide ppo.steps_per_env and ppo.minibatch (whole sequences)",
                ));
            }
            if self.offline.is_some() {
                return Err(invalid(
                    "offline",
                    "set",
                    "training from bags is for the feed-forward obstacle network; recurrent networks (the pipeline task, network.recurrent) train online",
                ));
            }
        }
        if self.task == TaskKind::Pipeline {
            self.pipeline_reward
                .validate()
                .map_err(|e| invalid("pipeline_reward", e, "see the reward weights"))?;
            self.extractor
                .validate()
                .map_err(|e| invalid("extractor", e, "see docs/reward.md"))?;
            if self.end_after_unseen_frames == Some(0) {
                return Err(invalid(
                    "end_after_unseen_frames",
                    0,
                    "must be at least 1 (camera frames)",
                ));
            }
        } else if self.end_after_unseen_frames.is_some() {
            return Err(invalid(
                "end_after_unseen_frames",
                "set",
                "is for the pipeline task (camera frames without a pipe)",
            ));
        } else if self.centre_line_input {
            return Err(invalid(
                "centre_line_input",
                true,
                "is for the pipeline task (the pipe's centre line in the camera frame)",
            ));
        }
        if let Some(v) = &self.vehicle_randomization {
            v.validate()
                .map_err(|e| invalid("vehicle_randomization", e, "fractions in [0, 1)"))?;
        }
        if let Some(o) = &self.offline {
            if o.bags.is_empty() && o.pilot_episodes == 0 {
                return Err(invalid(
                    "offline.bags",
                    "[]",
                    "needs at least one bag (or offline.pilot_episodes)",
                ));
            }
            if o.iterations == 0 {
                return Err(invalid("offline.iterations", 0, "must be at least 1"));
            }
            if self.init.is_none() {
                return Err(invalid(
                    "init",
                    "none",
                    "offline training needs the model that recorded the bags (its normalisation is their observations')",
                ));
            }
            if o.behaviour_cloning && o.online {
                return Err(invalid(
                    "offline.online",
                    true,
                    "behaviour cloning runs on the bags alone; fine-tune its model online in a second run",
                ));
            }
        }
        self.reward
            .validate()
            .map_err(|e| invalid("reward", e, "see the reward weights"))
    }

    /// Whether the network carries an LSTM (recurrent PPO).
    pub fn recurrent(&self) -> bool {
        self.task == TaskKind::Pipeline || self.network.recurrent
    }

    /// Whether iterations collect online rollouts.
    pub fn online(&self) -> bool {
        self.offline.as_ref().is_none_or(|o| o.online)
    }

    /// Samples per batch.
    pub fn batch(&self) -> usize {
        self.ppo.envs * self.ppo.steps_per_env
    }

    /// Batches in the whole run (at least one): `offline.iterations` when training
    /// from bags, else `ppo.total_steps` online steps.
    pub fn iterations(&self) -> u64 {
        match &self.offline {
            Some(o) => o.iterations,
            None => (self.ppo.total_steps / self.batch() as u64).max(1),
        }
    }
}
