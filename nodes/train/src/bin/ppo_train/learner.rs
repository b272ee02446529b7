//! `ppo_train train --learner`: the trainer's updates on rollout workers' batches
//! instead of its own rollouts, over DDS (docs/distributed.md). Each new network is
//! published as a model version; a batch is taken once, from a worker run this learner
//! seeded, of the current version or at most `max_staleness` versions before it.

use anyhow::{Context, Result};
use auv_policy::model_chunks::{CHUNK_BYTES, split};
use auv_runtime::{NodeConfig, RosArgs, RosEnv, RosNode, Shutdown};
use auv_train::Trainer;
use auv_train::distributed::experience::{Experience, check, into_experience};
use auv_train::distributed::fleet::Refusal;
use auv_train::distributed::wire::LearnerEnds;
use std::io::IsTerminal;
use std::time::Duration;

/// How the learner takes batches.
pub struct Settings {
    pub max_staleness: u64,
    /// Stop once this many env steps are done.
    pub stop_at_steps: u64,
}

/// Publishes the trainer's current network as its model version.
fn publish(trainer: &Trainer, ends: &LearnerEnds, finished: bool) -> Result<()> {
    let bytes = trainer.model_bytes();
    for c in split(trainer.model_version(), &bytes, finished, CHUNK_BYTES) {
        ends.model.publish(c)?;
    }
    Ok(())
}

fn refusal_line(r: &Refusal) -> Option<String> {
    match r {
        // Expected while workers overlap an update: counted, said in the summary.
        Refusal::Stale { .. } => None,
        other => Some(other.to_string()),
    }
}

/// The next update's batches once `pending` holds `need` rows within the staleness
/// bound: the newest first, until they make `need`. Older ones wait for the next
/// update; those that went stale meanwhile are dropped and counted.
fn take_update(
    trainer: &mut Trainer,
    pending: &mut Vec<Experience>,
    need: usize,
    bound: u64,
) -> Option<Vec<Experience>> {
    let rows = |p: &[Experience]| p.iter().map(|e| e.rollout.log_probs.len()).sum::<usize>();
    if rows(pending) < need {
        return None;
    }
    let current = trainer.model_version();
    let (fresh, stale): (Vec<_>, Vec<_>) = std::mem::take(pending)
        .into_iter()
        .partition(|e| current - e.version <= bound);
    for e in &stale {
        trainer.fleet_mut().expired(e.worker_nonce);
    }
    *pending = fresh;
    if rows(pending) < need {
        return None;
    }
    // Newest version first, and within a version one batch of each worker in turn
    // (then arrival order), so that a fast worker does not crowd the others out.
    let mut turn = std::collections::HashMap::new();
    let mut ranked: Vec<(usize, Experience)> = std::mem::take(pending)
        .into_iter()
        .map(|e| {
            let k = turn.entry((e.version, e.worker_nonce)).or_insert(0);
            *k += 1;
            (*k, e)
        })
        .collect();
    // Stable: arrival order stays among equal keys.
    ranked.sort_by_key(|(rank, e)| (std::cmp::Reverse(e.version), *rank));
    *pending = ranked.into_iter().map(|(_, e)| e).collect();
    let mut taken = 0;
    let mut split = 0;
    while taken < need {
        taken += pending[split].rollout.log_probs.len();
        split += 1;
    }
    let rest = pending.split_off(split);
    let batches = std::mem::replace(pending, rest);
    for e in &batches {
        let n = e.rollout.log_probs.len() as u64;
        trainer.fleet_mut().trained(e.worker_nonce, n);
    }
    Some(batches)
}

/// Runs the learner until the config's step budget, `stop_at_steps` or a signal;
/// whether the run got to its end (false: interrupted, checkpointed).
pub fn run(trainer: &mut Trainer, s: &Settings) -> Result<bool> {
    let widths = trainer.widths().context(
        "--learner trains the obstacle task's feed-forward network (network.recurrent false)",
    )?;
    let mut node = RosNode::start(
        NodeConfig {
            name: "learner",
            namespace: "/",
            params: Vec::new(),
        },
        RosArgs::parse(Vec::new())?,
        RosEnv::from_env()?,
        Shutdown::on_signals().context("cannot install signal handlers")?,
    )?;
    let chunks = trainer.model_bytes().len().div_ceil(CHUNK_BYTES).max(1);
    let ends = LearnerEnds::new(&mut node, chunks)?;
    let stop = node.stop().clone();
    let need = trainer.config.batch();
    publish(trainer, &ends, false)?;
    eprintln!(
        "learner: model version {} on /train/model ({chunks} chunk(s)); waiting for workers \
         on /train/hello, {need} env steps per update, batches up to {} version(s) old",
        trainer.model_version(),
        s.max_staleness
    );
    let iterations = trainer.config.iterations();
    let tty = std::io::stderr().is_terminal();
    let mut pending: Vec<Experience> = Vec::new();
    let mut steps = 0;
    while !trainer.done() && steps < s.stop_at_steps && !stop.is_requested() {
        let mut idle = true;
        while let Some(hello) = ends.hello.try_recv()? {
            idle = false;
            let known = trainer.fleet().workers.contains_key(&hello.nonce);
            match trainer.fleet_mut().assign(&hello) {
                Ok(a) => {
                    if !known {
                        eprintln!(
                            "learner: worker {} joined with {} environments: seeds {} .. {}",
                            a.worker,
                            hello.envs,
                            a.first_seed,
                            a.first_seed + a.seed_count - 1
                        );
                    }
                    ends.assignments.publish(a)?;
                }
                Err(e) => log::error!("learner: worker {}: {e}", hello.worker),
            }
        }
        while let Some(b) = ends.experience.try_recv()? {
            idle = false;
            let current = trainer.model_version();
            let admitted =
                trainer
                    .fleet_mut()
                    .admit(&b, current, s.max_staleness, |first, count| {
                        check(&b, widths, (first, count))
                    });
            match admitted {
                Ok(()) => pending.push(into_experience(b, widths)),
                Err(r) => {
                    if let Some(line) = refusal_line(&r) {
                        log::warn!("learner: {line}");
                    }
                }
            }
        }
        if let Some(batches) = take_update(trainer, &mut pending, need, s.max_staleness) {
            let m = trainer.learn(batches)?;
            steps = m.env_steps;
            trainer.checkpoint()?;
            publish(trainer, &ends, false)?;
            let line = crate::progress_line(&m, iterations, true, trainer.config.task);
            if tty {
                eprint!("\r{line}\x1b[K");
            } else {
                eprintln!("{line}");
            }
            continue;
        }
        if idle {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    if tty {
        eprintln!();
    }
    if !pending.is_empty() {
        let rows: usize = pending.iter().map(|e| e.rollout.log_probs.len()).sum();
        eprintln!(
            "learner: {} batch(es) of {rows} env steps received after the last update are not trained on",
            pending.len()
        );
    }
    trainer.checkpoint()?;
    let interrupted = stop.is_requested() && !trainer.done() && steps < s.stop_at_steps;
    if interrupted {
        // The workers keep their seeds and wait for a learner resumed from the
        // checkpoint (`--resume --learner`).
        eprintln!(
            "learner: interrupted at update {} ({steps} env steps); checkpointed, \
             --resume --learner goes on with the running workers",
            trainer.model_version() - 1
        );
    } else {
        publish(trainer, &ends, true)?;
        ends.model.wait_delivered(auv_runtime::DELIVERY_WAIT)?;
    }
    let summary = trainer.out_dir().join("workers.json");
    std::fs::write(&summary, serde_json::to_string_pretty(trainer.fleet())?)
        .with_context(|| format!("cannot write {}", summary.display()))?;
    for (nonce, r) in &trainer.fleet().workers {
        eprintln!(
            "learner: {} (run {nonce:#018x}): {} batches taken ({} env steps), {} stale, {} repeated, {} refused",
            r.worker, r.accepted, r.accepted_rows, r.stale, r.repeated, r.rejected
        );
    }
    if trainer.fleet().unknown > 0 {
        eprintln!(
            "learner: {} batches from worker runs it never seeded were refused",
            trainer.fleet().unknown
        );
    }
    node.shutdown(Duration::from_millis(200));
    Ok(!interrupted)
}
