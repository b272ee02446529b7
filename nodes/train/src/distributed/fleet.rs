//! The learner's table of rollout workers: the episode seeds it gave each worker run,
//! the batches it took from each, and the rule that decides whether a batch is taken.
//! It is part of the learner's checkpoint, so a restarted learner knows its workers
//! and their seeds again.

use auv_msgs::auv::{ExperienceBatch, WorkerAssignment, WorkerHello};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Distributed runs draw training seeds from [2^38, 2^39): above a single-host run's
/// (below 2^38 for config seeds under 2^18) and below the validation seeds (2^39).
pub const SEED_FLOOR: u64 = 1 << 38;
/// Seeds per worker run: 2^20, over 100 000 episodes for each of 8 environments.
pub const BLOCK: u64 = 1 << 20;
/// Worker runs one learner can seed (2^18).
pub const BLOCKS: u64 = SEED_FLOOR / BLOCK;

/// What the learner knows of one worker run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkerRecord {
    pub worker: String,
    pub first_seed: u64,
    pub seed_count: u64,
    /// The last batch sequence number taken (batches come in order from one writer).
    pub last_sequence: Option<u64>,
    /// Batches trained on, and their rows (env steps).
    pub accepted: u64,
    pub accepted_rows: u64,
    /// Batches of a model older than the staleness bound, on arrival or by the time an
    /// update had room for them.
    pub stale: u64,
    /// Batches seen before (repeats).
    pub repeated: u64,
    /// Batches that failed a check (shapes, values, seeds).
    pub rejected: u64,
}

/// Every worker run a learner has seeded, by nonce.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Fleet {
    pub next_block: u64,
    pub workers: BTreeMap<u64, WorkerRecord>,
    /// Batches from nonces the learner never seeded.
    pub unknown: u64,
}

/// Why a batch was not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("batch from worker {worker} (nonce {nonce:#x}), which this learner never gave seeds")]
    Unknown { worker: String, nonce: u64 },
    #[error("worker {worker}: batch {sequence} arrived again (last taken {last})")]
    Repeated {
        worker: String,
        sequence: u64,
        last: u64,
    },
    #[error(
        "worker {worker}: batch {sequence} is of model version {version}, more than \
         {bound} behind the current {current}; dropped"
    )]
    Stale {
        worker: String,
        sequence: u64,
        version: u64,
        current: u64,
        bound: u64,
    },
    #[error(
        "worker {worker}: batch {sequence} is of model version {version}, which this learner has not published (current {current})"
    )]
    Future {
        worker: String,
        sequence: u64,
        version: u64,
        current: u64,
    },
    #[error("worker {worker}: batch {sequence}: {reason}")]
    Invalid {
        worker: String,
        sequence: u64,
        reason: String,
    },
    #[error("no seeds left: this learner has seeded {0} worker runs")]
    Exhausted(u64),
}

impl Fleet {
    /// The seeds of the worker run that says `hello`: its existing assignment, or the
    /// next free block.
    pub fn assign(&mut self, hello: &WorkerHello) -> Result<WorkerAssignment, Refusal> {
        if !self.workers.contains_key(&hello.nonce) {
            if self.next_block >= BLOCKS {
                return Err(Refusal::Exhausted(self.next_block));
            }
            let first_seed = SEED_FLOOR + self.next_block * BLOCK;
            self.next_block += 1;
            self.workers.insert(
                hello.nonce,
                WorkerRecord {
                    worker: hello.worker.clone(),
                    first_seed,
                    seed_count: BLOCK,
                    last_sequence: None,
                    accepted: 0,
                    accepted_rows: 0,
                    stale: 0,
                    repeated: 0,
                    rejected: 0,
                },
            );
        }
        let r = &self.workers[&hello.nonce];
        Ok(WorkerAssignment {
            worker: r.worker.clone(),
            nonce: hello.nonce,
            first_seed: r.first_seed,
            seed_count: r.seed_count,
        })
    }

    /// Decides on one batch while the learner's model is `current`, taking batches of
    /// versions `current - bound ..= current`; `check` validates the batch's contents
    /// against the worker's seeds (first, count). Counts the outcome either way.
    pub fn admit(
        &mut self,
        b: &ExperienceBatch,
        current: u64,
        bound: u64,
        check: impl FnOnce(u64, u64) -> Result<(), String>,
    ) -> Result<(), Refusal> {
        let Some(r) = self.workers.get_mut(&b.worker_nonce) else {
            self.unknown += 1;
            return Err(Refusal::Unknown {
                worker: b.worker.clone(),
                nonce: b.worker_nonce,
            });
        };
        let (worker, sequence) = (r.worker.clone(), b.sequence);
        if let Some(last) = r.last_sequence.filter(|&l| sequence <= l) {
            r.repeated += 1;
            return Err(Refusal::Repeated {
                worker,
                sequence,
                last,
            });
        }
        if b.model_version > current {
            r.rejected += 1;
            return Err(Refusal::Future {
                worker,
                sequence,
                version: b.model_version,
                current,
            });
        }
        if current - b.model_version > bound {
            r.stale += 1;
            r.last_sequence = Some(sequence);
            return Err(Refusal::Stale {
                worker,
                sequence,
                version: b.model_version,
                current,
                bound,
            });
        }
        if let Err(reason) = check(r.first_seed, r.seed_count) {
            r.rejected += 1;
            return Err(Refusal::Invalid {
                worker,
                sequence,
                reason,
            });
        }
        r.last_sequence = Some(sequence);
        Ok(())
    }

    /// Counts a batch of `nonce`'s that an update trained on.
    pub fn trained(&mut self, nonce: u64, rows: u64) {
        if let Some(r) = self.workers.get_mut(&nonce) {
            r.accepted += 1;
            r.accepted_rows += rows;
        }
    }

    /// Counts an admitted batch of `nonce`'s that went stale before an update took it.
    pub fn expired(&mut self, nonce: u64) {
        if let Some(r) = self.workers.get_mut(&nonce) {
            r.stale += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hello(nonce: u64) -> WorkerHello {
        WorkerHello {
            worker: format!("w{nonce}"),
            nonce,
            envs: 4,
        }
    }

    fn batch(nonce: u64, sequence: u64, version: u64) -> ExperienceBatch {
        ExperienceBatch {
            worker: format!("w{nonce}"),
            worker_nonce: nonce,
            sequence,
            model_version: version,
            envs: 2,
            steps: 3,
            ..ExperienceBatch::default()
        }
    }

    #[test]
    fn worker_runs_get_disjoint_blocks_below_the_validation_seeds() {
        let mut f = Fleet::default();
        let a = f.assign(&hello(1)).unwrap();
        let b = f.assign(&hello(2)).unwrap();
        assert_eq!(
            f.assign(&hello(1)).unwrap(),
            a,
            "a repeated hello keeps its seeds"
        );
        assert_eq!(a.first_seed, SEED_FLOOR);
        assert_eq!(b.first_seed, a.first_seed + a.seed_count);
        f.next_block = BLOCKS - 1;
        let last = f.assign(&hello(3)).unwrap();
        assert_eq!(
            last.first_seed + last.seed_count,
            crate::config::VALIDATION_SEED_FLOOR
        );
        assert_eq!(f.assign(&hello(4)), Err(Refusal::Exhausted(BLOCKS)));
    }

    #[test]
    fn batches_are_taken_once_and_within_the_staleness_bound() {
        let mut f = Fleet::default();
        f.assign(&hello(1)).unwrap();
        let ok = |_: u64, _: u64| Ok(());
        assert_eq!(f.admit(&batch(1, 0, 5), 5, 1, ok), Ok(()));
        assert!(matches!(
            f.admit(&batch(1, 0, 5), 5, 1, ok),
            Err(Refusal::Repeated { .. })
        ));
        assert_eq!(f.admit(&batch(1, 1, 4), 5, 1, ok), Ok(()));
        assert!(matches!(
            f.admit(&batch(1, 2, 3), 5, 1, ok),
            Err(Refusal::Stale { .. })
        ));
        assert!(matches!(
            f.admit(&batch(1, 3, 6), 5, 1, ok),
            Err(Refusal::Future { .. })
        ));
        let bad = f.admit(&batch(1, 4, 5), 5, 1, |_, _| {
            Err("seed 7 is not the worker's".into())
        });
        assert!(bad.unwrap_err().to_string().contains("seed 7"));
        assert!(matches!(
            f.admit(&batch(9, 0, 5), 5, 1, ok),
            Err(Refusal::Unknown { .. })
        ));
        f.trained(1, 6);
        f.expired(1);
        let r = &f.workers[&1];
        assert_eq!(
            (r.accepted, r.accepted_rows, r.repeated, r.stale, r.rejected),
            (1, 6, 1, 2, 2)
        );
        assert_eq!(f.unknown, 1);
    }
}
