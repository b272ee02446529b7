//! Training is a function of its config and seed: the same run twice exports the same
//! model.onnx byte for byte, on one rayon thread as on two (environments step in
//! parallel and burn's CPU kernels split their work across the pool), for the sonar
//! MLP and the camera CNN-LSTM.

use auv_train::Trainer;
use auv_train::config::TrainConfig;
use auv_train::trainer::files;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped config of `task`, shrunk to a couple of small iterations.
fn small(task: &str) -> TrainConfig {
    let mut c =
        TrainConfig::load(&root().join(format!("nodes/train/configs/{task}.yaml"))).unwrap();
    if task == "pipeline" {
        c.ppo.envs = 2;
        c.ppo.steps_per_env = 16;
        c.ppo.minibatch = 16;
        c.ppo.total_steps = 64;
    } else {
        c.ppo.envs = 8;
        c.ppo.steps_per_env = 64;
        c.ppo.minibatch = 128;
        c.ppo.total_steps = 8 * 64 * 2;
    }
    c.ppo.epochs = 2;
    c.eval.episodes = 1;
    c.model_version = "test".into();
    c
}

/// The model a run of `config` exports, trained on a pool of `threads` threads.
fn trained(config: &TrainConfig, threads: usize, name: &str) -> Vec<u8> {
    let out = std::env::temp_dir().join(format!("auv_determinism_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut t = Trainer::new(config.clone(), &out).unwrap();
        while !t.done() {
            t.iterate().unwrap();
        }
        t.export(&out.join(files::MODEL)).unwrap();
    });
    let bytes = std::fs::read(out.join(files::MODEL)).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    bytes
}

fn assert_deterministic(task: &str) {
    let config = small(task);
    let first = trained(&config, 2, &format!("{task}_a"));
    let again = trained(&config, 2, &format!("{task}_b"));
    let single = trained(&config, 1, &format!("{task}_c"));
    assert!(first.len() > 1000, "{} bytes", first.len());
    assert!(first == again, "{task}: two runs of the same seed differ");
    assert!(
        first == single,
        "{task}: one thread and two give different models"
    );
    // The seed matters: another one trains another model.
    let mut other = config;
    other.seed += 1;
    assert!(
        trained(&other, 2, &format!("{task}_d")) != first,
        "{task}: the seed changed nothing"
    );
}

#[test]
fn the_obstacle_model_is_the_same_bytes_for_the_same_seed_on_one_or_two_threads() {
    assert_deterministic("obstacle");
}

#[test]
fn the_pipeline_model_is_the_same_bytes_for_the_same_seed_on_one_or_two_threads() {
    assert_deterministic("pipeline");
}
