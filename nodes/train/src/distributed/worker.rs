//! A rollout worker's core: the config's environments on the seeds the learner gave
//! this worker run, the model it was last sent (the feed-forward obstacle network,
//! normalising with the model's own statistics as policy_node does), and one rollout
//! per call as an [`ExperienceBatch`]. No DDS: `rollout_worker` wires it to topics.

use crate::compute::Compute;
use crate::config::{TaskKind, TrainConfig};
use crate::distributed::experience::to_message;
use crate::env::{ObstacleEnv, encoder_meta, vectorised};
use crate::import;
use crate::normalize::{RewardScale, RunningStats};
use crate::plain_net::PlainNet;
use crate::rollout::{Carry, ObsStats, Rollout};
use crate::trainer::{TrainError, check_init, frozen_stats, training_scenario};
use auv_msgs::auv::{ExperienceBatch, WorkerAssignment};
use auv_policy::contract::EncoderMeta;
use burn::module::Module;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::path::Path;

/// The model a worker acts with.
struct Acting {
    version: u64,
    policy: PlainNet,
    stats: ObsStats,
}

/// One worker run.
pub struct Worker {
    config: TrainConfig,
    encoder: EncoderMeta,
    envs: Vec<ObstacleEnv>,
    seeds: (u64, u64),
    acting: Option<Acting>,
    scale: Option<RewardScale>,
    nonce: u64,
    sequence: u64,
}

impl Worker {
    /// `envs` environments of `config`'s scenario on the seeds of `assignment`:
    /// environment i's episode k is seeded `first_seed + k * envs + i`.
    pub fn new(
        config: &TrainConfig,
        envs: usize,
        assignment: &WorkerAssignment,
    ) -> Result<Worker, TrainError> {
        if config.task != TaskKind::Obstacle || config.network.recurrent {
            return Err(TrainError::Distributed(
                "rollout workers run the obstacle task with a feed-forward network \
                 (network.recurrent false) for now"
                    .into(),
            ));
        }
        if envs == 0 {
            return Err(TrainError::Distributed(
                "a worker needs at least 1 environment".into(),
            ));
        }
        let mut config = config.clone();
        config.ppo.envs = envs;
        let scenario = training_scenario(&config)?;
        let encoder = EncoderMeta::Obstacle(encoder_meta(&scenario, &config.strategies)?);
        let envs = vectorised(&scenario, &config, assignment.first_seed)?;
        let scale = config
            .ppo
            .norm_reward
            .then(|| RewardScale::new(config.ppo.envs, config.ppo.gamma, 10.0));
        Ok(Worker {
            encoder,
            envs,
            seeds: (assignment.first_seed, assignment.seed_count),
            acting: None,
            scale,
            nonce: assignment.nonce,
            sequence: 0,
            config,
        })
    }

    /// The version of the model the worker acts with, once it has one.
    pub fn version(&self) -> Option<u64> {
        self.acting.as_ref().map(|a| a.version)
    }

    /// Acts with the model file at `path` (version `version` of the learner's) from now
    /// on; a model of another encoder or action mapping than the config's is refused.
    pub fn load(&mut self, version: u64, path: &Path) -> Result<(), TrainError> {
        let device = Compute::Cpu.device()?;
        let (net, meta) = import::obstacle_net(path, &device)?;
        check_init(path, &meta, &self.encoder, &self.config)?;
        let mut stats = frozen_stats(&meta);
        stats.observed = Some((
            RunningStats::empty(meta.sensor_len()),
            RunningStats::empty(meta.motion_len()),
        ));
        self.acting = Some(Acting {
            version,
            policy: PlainNet::of(&net.valid()),
            stats,
        });
        Ok(())
    }

    /// One rollout of `ppo.steps_per_env` steps of every environment with the current
    /// model, as the message the learner takes (the caller sets the header and the
    /// worker's name).
    pub fn collect(&mut self) -> Result<ExperienceBatch, TrainError> {
        let Some(a) = &mut self.acting else {
            return Err(TrainError::Distributed(
                "the worker has no model yet".into(),
            ));
        };
        let steps = self.config.ppo.steps_per_env;
        let mut rng =
            Pcg64Mcg::seed_from_u64(self.nonce ^ self.sequence.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        if let Some((s, m)) = &mut a.stats.observed {
            *s = RunningStats::empty(s.len());
            *m = RunningStats::empty(m.len());
        }
        let n = self.envs.len();
        let r = Rollout::collect(
            &mut self.envs,
            steps,
            steps,
            &a.policy,
            &mut Carry {
                state: (),
                starts: vec![false; n],
            },
            &mut a.stats,
            self.scale.as_mut(),
            &mut rng,
        )?;
        let (first, count) = self.seeds;
        if let Some(e) = r
            .episodes
            .iter()
            .find(|e| !(first..first.saturating_add(count)).contains(&e.seed))
        {
            return Err(TrainError::Distributed(format!(
                "this worker run has used its {count} episode seeds (episode seed {}); \
                 restart it for a new block",
                e.seed
            )));
        }
        let (s, m) = a.stats.observed.as_ref().expect("set in load");
        let mut b = to_message(&r, a.version, s, m);
        b.worker_nonce = self.nonce;
        b.sequence = self.sequence;
        self.sequence += 1;
        Ok(b)
    }
}
