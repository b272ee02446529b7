//! Trainer throughput, in one run: PPO minibatch updates per second of the obstacle
//! MLP (forward + loss + backward + global-norm clip + Adam, minibatch 64) beside
//! PyTorch on the CPU with the same shapes (tests/python/bench_ppo_torch.py, torch
//! from launch_scripts/setup_torch_venv.sh), and the rollout throughput of the
//! vectorised environments (simulator, sonar, reward, encoder and policy forward).
//!
//! `launch_scripts/bench_train.sh`, or
//! `AUV_TORCH_VENV=... cargo bench -p auv_train --bench update [-- --seconds S --rounds R]
//! [--only CASE]... [--threads N] [--device cuda:N]` (updates on 1 and 2 threads, both
//! sides, unless `--threads` names one) (the updates on a GPU, in a build with the `cuda`
//! feature: launch_scripts/bench_gpu.sh).

use auv_reward::ExtractorParams;
use auv_train::TrainConfig;
use auv_train::compute::Compute;
use auv_train::env::vectorised;
use auv_train::lstm_net::{LstmNet, LstmSizes, LstmState, SensorShape};
use auv_train::net::{MlpSizes, ObstacleNet};
use auv_train::normalize::RunningStats;
use auv_train::pipeline_env;
use auv_train::plain_net::PlainNet;
use auv_train::ppo::{LossConfig, LossInputs, ppo_loss};
use auv_train::recurrent::RecurrentPolicy;
use auv_train::rollout::{Carry, ObsStats, Rollout, RolloutPolicy};
use auv_train::update::{Minibatch, apply, step};
use burn::module::Module;
use burn::optim::AdamConfig;
use burn::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| v.parse().expect("a number"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn gaussian(n: usize, rng: &mut Pcg64Mcg) -> Vec<f32> {
    (0..n).map(|_| StandardNormal.sample(rng)).collect()
}

/// Samples/s of `step` (which does `samples` samples' work on the state it is given
/// and returns it) after `warmup` untimed calls: one value per round of `seconds`.
fn rates<S>(
    seconds: f64,
    rounds: usize,
    warmup: usize,
    samples: usize,
    mut state: S,
    mut step: impl FnMut(S) -> S,
) -> Vec<f64> {
    for _ in 0..warmup {
        state = step(state);
    }
    let mut rates = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let t = Instant::now();
        let mut k = 0;
        while t.elapsed().as_secs_f64() < seconds {
            state = step(state);
            k += 1;
        }
        rates.push((k * samples) as f64 / t.elapsed().as_secs_f64());
    }
    rates
}

/// Samples/s of obstacle-MLP minibatch updates, one value per round.
fn burn_updates(d: &Device, seconds: f64, rounds: usize) -> Vec<f64> {
    let d = d.clone();
    let sizes = MlpSizes {
        sensor: 5,
        motion: 8,
        hidden: 64,
        actions: 2,
    };
    let net = ObstacleNet::new(sizes, -0.5, 0, &d);
    let mut optim = AdamConfig::new().with_epsilon(1e-5).init();
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let n = 64;
    let t2 = |v: Vec<f32>, w: usize| Tensor::<2>::from_data(TensorData::new(v, [n, w]), &d);
    let t1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [n]), &d);
    let (s, m, a) = (
        gaussian(n * 5, &mut rng),
        gaussian(n * 8, &mut rng),
        gaussian(n * 2, &mut rng),
    );
    let (lp, adv, ret, v) = (
        gaussian(n, &mut rng)
            .iter()
            .map(|x| x - 2.0)
            .collect::<Vec<_>>(),
        gaussian(n, &mut rng),
        gaussian(n, &mut rng),
        gaussian(n, &mut rng),
    );
    let c = LossConfig {
        clip: 0.2,
        value_coef: 0.5,
        entropy_coef: 0.0,
        cloning: false,
    };
    let one = |net: ObstacleNet| {
        let batch = Minibatch {
            sensor: t2(s.clone(), 5),
            motion: t2(m.clone(), 8),
            loss: LossInputs {
                actions: t2(a.clone(), 2),
                old_log_prob: t1(lp.clone()),
                advantages: t1(adv.clone()),
                returns: t1(ret.clone()),
                old_values: t1(v.clone()),
            },
        };
        step(net, &mut optim, batch, c, 3e-4, 0.5)
            .expect("finite")
            .0
    };
    rates(seconds, rounds, 20, n, net, one)
}

/// Samples/s of CNN-LSTM minibatch updates (8 sequences x 8 steps of 84 x 84
/// frames, backpropagation through the 8 steps), one value per round.
fn burn_pipeline_updates(d: &Device, seconds: f64, rounds: usize) -> Vec<f64> {
    let d = d.clone();
    let sizes = LstmSizes {
        sensor: SensorShape::Frame {
            width: 84,
            height: 84,
        },
        motion: 5,
        lstm: 64,
        hidden: 64,
        actions: 2,
    };
    let net = LstmNet::new(sizes, -0.5, 0, &d);
    let mut optim = AdamConfig::new().with_epsilon(1e-5).init();
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let (seqs, steps) = (8, 8);
    let n = seqs * steps;
    let image: Vec<f32> = (0..n * 84 * 84)
        .map(|i| ((i * 7919) % 251) as f32 / 250.0)
        .collect();
    let (m, a) = (gaussian(n * 5, &mut rng), gaussian(n * 2, &mut rng));
    let (lp, adv, ret, v) = (
        gaussian(n, &mut rng)
            .iter()
            .map(|x| x - 2.0)
            .collect::<Vec<_>>(),
        gaussian(n, &mut rng),
        gaussian(n, &mut rng),
        gaussian(n, &mut rng),
    );
    let c = LossConfig {
        clip: 0.2,
        value_coef: 0.5,
        entropy_coef: 0.0,
        cloning: false,
    };
    let starts = vec![false; n];
    let t1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [n]), &d);
    let t2 = |v: Vec<f32>, w: usize| Tensor::<2>::from_data(TensorData::new(v, [n, w]), &d);
    let one = |net: LstmNet| {
        let (heads, _) = net.forward_sequences(
            Tensor::from_data(TensorData::new(image.clone(), [n, 84 * 84]), &d),
            t2(m.clone(), 5),
            LstmState::zeros(seqs, 64, &d),
            &starts,
        );
        let loss = ppo_loss(
            heads.mean,
            net.log_std.val(),
            heads.value,
            LossInputs {
                actions: t2(a.clone(), 2),
                old_log_prob: t1(lp.clone()),
                advantages: t1(adv.clone()),
                returns: t1(ret.clone()),
                old_values: t1(v.clone()),
            },
            c,
        );
        apply(net, &mut optim, loss, 3e-4, 0.5).expect("finite").0
    };
    rates(seconds, rounds, 3, n, net, one)
}

/// PyTorch's samples/s of one round of the same update on `threads` threads, or why it
/// could not run.
fn torch_updates(root: &Path, case: &str, threads: usize, seconds: f64) -> Result<f64, String> {
    let venv = std::env::var_os("AUV_TORCH_VENV")
        .map(PathBuf::from)
        .ok_or("AUV_TORCH_VENV is not set: run launch_scripts/bench_train.sh")?;
    let out = std::process::Command::new(venv.join("bin/python"))
        .arg(root.join("tests/python/bench_ppo_torch.py"))
        .args(["--case", case, "--json"])
        .args([
            "--threads",
            &threads.to_string(),
            "--seconds",
            &seconds.to_string(),
            "--rounds",
            "1",
        ])
        .output()
        .map_err(|e| format!("running {}: {e}", venv.display()))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| e.to_string())?;
    v["cases"][0]["samples_per_s"]
        .as_f64()
        .ok_or_else(|| format!("no samples_per_s in {v}"))
}

/// Env steps/s of rollouts of the shipped config's environments (16 x 256 steps).
fn rollout_steps(root: &Path, rounds: usize) -> Vec<f64> {
    let config = TrainConfig::load(&root.join("nodes/train/configs/obstacle_ideal.yaml")).unwrap();
    let scenario = auv_sim::Scenario::load(&config.scenario).unwrap();
    let mut envs = vectorised(&scenario, &config, 0).unwrap();
    let d = Device::flex();
    let sizes = MlpSizes {
        sensor: 5,
        motion: 8,
        hidden: 64,
        actions: 2,
    };
    let policy = PlainNet::of(&ObstacleNet::new(sizes, -0.5, 0, &d).valid());
    let mut stats = ObsStats {
        sensor: RunningStats::new(5),
        motion: RunningStats::fixed_from(8, 3),
        clip: 5.0,
        observed: None,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    (0..rounds)
        .map(|_| {
            let t = Instant::now();
            let r = Rollout::collect(
                &mut envs,
                config.ppo.steps_per_env,
                config.ppo.steps_per_env,
                &policy,
                &mut Carry {
                    state: (),
                    starts: vec![false; config.ppo.envs],
                },
                &mut stats,
                None,
                &mut rng,
            )
            .unwrap();
            r.rewards.len() as f64 / t.elapsed().as_secs_f64()
        })
        .collect()
}

/// Env steps/s of rollouts of the pipeline config's environments (8 x 32 steps:
/// simulator, camera render, Hough reward, encoder and the CNN-LSTM's forward pass)
/// with the reward's extraction `extractor`.
fn pipeline_rollout_steps(root: &Path, rounds: usize, extractor: &ExtractorParams) -> Vec<f64> {
    let mut config = TrainConfig::load(&root.join("nodes/train/configs/pipeline.yaml")).unwrap();
    config.extractor = extractor.clone();
    let scenario = auv_sim::Scenario::load(&config.scenario).unwrap();
    let mut envs = pipeline_env::vectorised(&scenario, &config, 0).unwrap();
    let d = Device::flex();
    let sizes = LstmSizes {
        sensor: SensorShape::Frame {
            width: 84,
            height: 84,
        },
        motion: 5,
        lstm: 64,
        hidden: 64,
        actions: 2,
    };
    let net = LstmNet::new(sizes, -1.0, 0, &d).valid();
    let policy = RecurrentPolicy {
        net: &net,
        device: &d,
    };
    let mut carry = Carry {
        state: policy.initial(envs.len()),
        starts: vec![true; envs.len()],
    };
    let mut stats =
        pipeline_env::obs_stats(&pipeline_env::pipeline_encoder_meta(extractor, false), 5.0);
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    (0..rounds)
        .map(|_| {
            let t = Instant::now();
            let r = Rollout::collect(
                &mut envs, 32, 8, &policy, &mut carry, &mut stats, None, &mut rng,
            )
            .unwrap();
            r.rewards.len() as f64 / t.elapsed().as_secs_f64()
        })
        .collect()
}

/// The cases `--only NAME` (repeatable) selects; all when none is named.
const CASES: [&str; 4] = [
    "obstacle-update",
    "pipeline-update",
    "pipeline-rollouts",
    "obstacle-rollouts",
];

fn selected() -> Vec<String> {
    let args: Vec<String> = std::env::args().collect();
    let only: Vec<String> = args
        .windows(2)
        .filter(|w| w[0] == "--only")
        .map(|w| w[1].clone())
        .collect();
    for name in &only {
        assert!(
            CASES.contains(&name.as_str()),
            "--only {name}: not a case; the cases are {}",
            CASES.join(", ")
        );
    }
    if only.is_empty() {
        CASES.iter().map(|c| c.to_string()).collect()
    } else {
        only
    }
}

/// One update case on `threads` threads: rounds of burn and of PyTorch taken in turn
/// (this machine's speed drifts between minutes), then the medians of each side and
/// of the rounds' ratios.
fn compare_update(
    backend: &str,
    threads: usize,
    rounds: usize,
    mut ours: impl FnMut() -> f64,
    mut torch: impl FnMut() -> Result<f64, String>,
) {
    let t = if threads == 1 { "thread" } else { "threads" };
    let (mut burn, mut reference, mut ratios) = (vec![], vec![], vec![]);
    let mut why_not = None;
    for _ in 0..rounds {
        let b = ours();
        burn.push(b);
        match torch() {
            Ok(r) => {
                reference.push(r);
                ratios.push(b / r);
            }
            Err(why) => why_not = Some(why),
        }
    }
    println!(
        "  {backend}, {threads} {t}: {:>8.0} samples/s",
        median(burn)
    );
    match why_not {
        Some(why) => println!("  PyTorch: not run: {why}"),
        None => println!(
            "  PyTorch CPU, {threads} {t}: {:>8.0} samples/s   burn / PyTorch = {:.2} (median of {rounds} rounds taken in turn)",
            median(reference),
            median(ratios)
        ),
    }
}

/// Runs `f` on a rayon pool of `threads` threads, thread i pinned to the i-th CPU this
/// process may use (as bench_ppo_torch.py pins PyTorch): burn's CPU kernels and gemm
/// take their threads from the pool they are called on. Unpinned, this machine's
/// scheduler made one-thread rounds vary by 1.7x from run to run.
fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    // SAFETY: cpu_set_t is plain data, zeroed is empty; the calls only read and write it.
    let allowed: Vec<usize> = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::sched_getaffinity(0, std::mem::size_of_val(&set), &mut set);
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(move |i| {
            // SAFETY: as above; 0 is the calling thread.
            unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(allowed[i % allowed.len()], &mut set);
                libc::sched_setaffinity(0, std::mem::size_of_val(&set), &set);
            }
        })
        .build()
        .expect("a thread pool")
        .install(f)
}

fn main() {
    let seconds = arg("--seconds", 2.0);
    let rounds = arg("--rounds", 5.0) as usize;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cases = selected();
    let args: Vec<String> = std::env::args().collect();
    let compute: Compute = args
        .windows(2)
        .find(|w| w[0] == "--device")
        .map_or(Ok(Compute::Cpu), |w| w[1].parse())
        .unwrap_or_else(|e| panic!("{e}"));
    let device = compute.device().unwrap_or_else(|e| panic!("{e}"));
    let backend = match compute {
        Compute::Cpu => "burn (flex)".to_string(),
        gpu => format!("burn ({gpu})"),
    };
    // Both sides on the same number of threads: each count asked for (default 1 and 2).
    let threads: Vec<usize> = match arg("--threads", 0.0) as usize {
        0 => vec![1, 2],
        n => vec![n],
    };
    let run = |name: &str| cases.iter().any(|c| c == name);
    type Updates = fn(&Device, f64, usize) -> Vec<f64>;
    let updates: [(&str, &str, &str, Updates); 2] = [
        (
            "obstacle-update",
            "PPO update, obstacle MLP, minibatch 64 (forward + loss + backward + clip + Adam):",
            "obstacle_mlp",
            burn_updates,
        ),
        (
            "pipeline-update",
            "PPO update, pipeline CNN-LSTM, 8 sequences x 8 steps of 84x84 (BPTT through the 8 steps):",
            "pipeline_cnn_lstm",
            burn_pipeline_updates,
        ),
    ];
    for (name, title, torch_case, ours) in updates {
        if !run(name) {
            continue;
        }
        println!("{title}");
        for &n in &threads {
            compare_update(
                &backend,
                n,
                rounds,
                || on_threads(n, || median(ours(&device, seconds, 1))),
                || torch_updates(&root, torch_case, n, seconds),
            );
        }
    }
    if run("pipeline-rollouts") {
        // The shipped model's extraction (the paper's chain) and today's default, in
        // turn.
        let (paper, default) = (ExtractorParams::paper(), ExtractorParams::default());
        let (mut with_paper, mut with_default) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            with_paper.extend(pipeline_rollout_steps(&root, 1, &paper));
            with_default.extend(pipeline_rollout_steps(&root, 1, &default));
        }
        let (p, d) = (median(with_paper), median(with_default));
        println!(
            "Rollouts, 8 envs x 32 steps of pipeline_generated (sim + camera + Hough reward + encoder + CNN-LSTM forward, all cores): {p:.0} env steps/s with the paper's extraction (the shipped config's), {d:.0} with the default one ({:.2}x)",
            d / p
        );
    }
    if run("obstacle-rollouts") {
        let steps = median(rollout_steps(&root, rounds));
        println!(
            "Rollouts, 16 envs x 256 steps of maze_simple (sim + sonar + reward + encoder + policy forward, all cores): {steps:.0} env steps/s"
        );
    }
}
