//! rollout_worker: runs a training config's environments in-process with the model the
//! learner (`ppo_train train --learner`) last published, and sends it each rollout as
//! an experience batch; docs/distributed.md.

use anyhow::{Context, Result};
use auv_msgs::auv::WorkerHello;
use auv_policy::model_chunks::Reassembly;
use auv_runtime::args::help_requested;
use auv_runtime::{NodeConfig, RosNode, Throttle, held_back};
use auv_train::TrainConfig;
use auv_train::distributed::wire::WorkerEnds;
use auv_train::distributed::worker::Worker;
use clap::{Arg, value_parser};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How long a worker that has sent its `ahead` batches waits for a new model before
/// it sends one more.
const PATIENCE: Duration = Duration::from_millis(500);

fn cli() -> clap::Command {
    clap::Command::new("rollout_worker")
        .about("Runs a training config's environments with the learner's latest model and sends it the experience (docs/distributed.md); ROS arguments follow --ros-args")
        .arg(Arg::new("config").long("config").required(true).value_parser(value_parser!(PathBuf)).help("the learner's training config YAML (scenario, reward, navigation, action mapping)"))
        .arg(Arg::new("envs").long("envs").value_parser(value_parser!(usize)).help("environments stepped at once (default: the config's ppo.envs)"))
        .arg(Arg::new("out").long("out").required(true).value_parser(value_parser!(PathBuf)).help("folder for the models received (model_v<N>.onnx)"))
        .arg(Arg::new("ahead").long("ahead").value_parser(value_parser!(u64).range(1..)).default_value("1").help("batches sent per model version before waiting for the next one; one more follows each half second the next version does not come (a learner short of workers is not left waiting). With N workers of R env steps each and a config of B per update, B / (N R) wastes nothing"))
}

/// Env steps a worker made, and how long it spent making them against how long it
/// has had a model: the share of its time the learner kept it busy.
#[derive(Default)]
struct Rate {
    steps: u64,
    collecting: Duration,
    since: Option<Instant>,
}

impl Rate {
    fn add(&mut self, started: Instant, steps: u64) {
        self.since.get_or_insert(started);
        self.steps += steps;
        self.collecting += started.elapsed();
    }

    fn line(&self) -> String {
        let wall = self.since.map_or(0.0, |t| t.elapsed().as_secs_f64());
        let busy = self.collecting.as_secs_f64();
        let per_s = |s: f64| self.steps as f64 / s.max(1e-9);
        format!(
            "{} env steps in {wall:.1} s: {:.0} env steps/s, {:.0} while collecting ({:.0} % of the time)",
            self.steps,
            per_s(wall),
            per_s(busy),
            100.0 * busy / wall.max(1e-9)
        )
    }
}

/// A number that tells this run from any other: wall clock and process id, mixed
/// (splitmix64).
fn nonce() -> u64 {
    let mut z = (auv_runtime::clock::wall_nanos() as u64) ^ (u64::from(std::process::id()) << 40);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn main() -> Result<()> {
    if help_requested() {
        cli().print_help()?;
        return Ok(());
    }
    let mut node = RosNode::from_env(NodeConfig {
        name: "rollout_worker",
        namespace: "/",
        params: Vec::new(),
    })?;
    let args = std::iter::once("rollout_worker".to_owned()).chain(node.user_args().iter().cloned());
    let m = cli()
        .try_get_matches_from(args)
        .unwrap_or_else(|e| e.exit());
    let path = m.get_one::<PathBuf>("config").expect("required");
    let out = m.get_one::<PathBuf>("out").expect("required").clone();
    let config = TrainConfig::load(path)?;
    config.validate()?;
    let envs = m
        .get_one::<usize>("envs")
        .copied()
        .unwrap_or(config.ppo.envs);
    let ahead = *m.get_one::<u64>("ahead").expect("default");
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let name = node.fully_qualified_name();
    let nonce = nonce();
    let ends = WorkerEnds::new(&mut node)?;
    let stop = node.stop().clone();

    log::info!("asking the learner on /train/hello for episode seeds (run {nonce:#018x})");
    let mut asked = Instant::now() - Duration::from_secs(1);
    let assignment = loop {
        if stop.is_requested() {
            node.shutdown(Duration::ZERO);
            return Ok(());
        }
        if asked.elapsed() >= Duration::from_secs(1) {
            ends.hello.publish(WorkerHello {
                worker: name.clone(),
                nonce,
                envs: envs as u32,
            })?;
            asked = Instant::now();
        }
        if let Some(a) = std::iter::from_fn(|| ends.assignments.try_recv().ok().flatten())
            .find(|a| a.nonce == nonce)
        {
            break a;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    log::info!(
        "episode seeds {} .. {} for {envs} environments of {}",
        assignment.first_seed,
        assignment.first_seed + assignment.seed_count - 1,
        config.scenario.display()
    );
    let mut worker = Worker::new(&config, envs, &assignment)?;
    let mut chunks = Reassembly::default();
    let mut sent_of_version = 0;
    // When the worker last got a model or sent past its `ahead`.
    let mut last_news = Instant::now();
    let mut waiting = Throttle::new(Duration::from_secs(5));
    let mut batches = 0u64;
    let mut rate = Rate::default();
    loop {
        if stop.is_requested() {
            log::info!("stopped after {batches} batches; {}", rate.line());
            break;
        }
        // Everything waiting first (a late joiner finds several versions), then only
        // the newest complete one is loaded.
        let mut newest = None;
        while let Some(c) = ends.model.try_recv()? {
            match chunks.push(c) {
                Ok(Some(model)) => newest = Some(model),
                Ok(None) => {}
                Err(e) => log::warn!("{e}; waiting for the next version"),
            }
        }
        let mut finished = false;
        if let Some(model) = newest {
            let file = out.join(format!("model_v{}.onnx", model.version));
            std::fs::write(&file, &model.bytes)
                .with_context(|| format!("cannot write {}", file.display()))?;
            worker.load(model.version, &file)?;
            log::info!(
                "acting with model version {} ({} bytes, SHA-256 {})",
                model.version,
                model.bytes.len(),
                model.sha256
            );
            sent_of_version = 0;
            last_news = Instant::now();
            finished = model.run_finished;
        }
        if finished {
            log::info!(
                "the learner finished its run; stopping after {batches} batches; {}",
                rate.line()
            );
            break;
        }
        let learners = ends.experience.subscription_count(&node);
        let why_not = match () {
            _ if worker.version().is_none() => Some("no model yet on /train/model"),
            _ if learners == 0 => Some("no learner subscribes to /train/experience"),
            _ => None,
        };
        if let Some(why) = why_not {
            if let Some(n) = waiting.hit() {
                log::warn!("waiting: {why}{}", held_back(n));
            }
        } else if sent_of_version < ahead || last_news.elapsed() >= PATIENCE {
            if sent_of_version >= ahead {
                last_news = Instant::now();
            }
            if waiting.clear() {
                log::info!("sending experience again");
            }
            let started = Instant::now();
            let mut b = worker.collect()?;
            rate.add(started, (b.envs * b.steps) as u64);
            b.worker = name.clone();
            b.header.stamp = node.clock().now();
            ends.experience.publish(b)?;
            sent_of_version += 1;
            batches += 1;
            continue;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    ends.experience.wait_delivered(auv_runtime::DELIVERY_WAIT)?;
    node.shutdown(Duration::from_millis(200));
    Ok(())
}
