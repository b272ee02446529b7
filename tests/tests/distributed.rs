//! A distributed run on this build's binaries, in the private network namespace: a
//! learner (`ppo_train train --learner`) and three rollout_workers over DDS on
//! scenarios/maze_short.yaml, with one worker killed mid-run and a fourth joining late.
//! The learner must train on every batch it took exactly once,
//! give each worker run its own seeds, and the late worker must start from the current
//! model, not the first.

use auv_tests::harness::{
    Guard, describe, fresh_domain, repo_root, require_private_netns, ros_command, workspace_binary,
};
use std::path::Path;
use std::time::{Duration, Instant};

/// The shipped stage-1 obstacle config on maze_short, 12 environments a batch (3
/// workers of 4), 524 288 env steps.
fn config(dir: &Path) -> std::path::PathBuf {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join("nodes/train/configs/obstacle_ideal.yaml"))
        .expect("obstacle_ideal.yaml");
    let scenario = root.join("scenarios/maze_short.yaml");
    let text = text
        .replace(
            "scenario: ../../../scenarios/maze_simple.yaml",
            &format!("scenario: {}", scenario.display()),
        )
        .replace("  envs: 16\n", "  envs: 12\n")
        .replace("  total_steps: 3000000\n", "  total_steps: 524288\n");
    assert!(
        text.contains("envs: 12") && text.contains("maze_short"),
        "{text}"
    );
    let path = dir.join("config.yaml");
    std::fs::write(&path, text).unwrap();
    path
}

fn worker(name: &str, domain: u16, config: &Path, out: &Path) -> Guard {
    let mut cmd = ros_command(workspace_binary("rollout_worker"), domain);
    cmd.arg("--config")
        .arg(config)
        .args(["--envs", "4", "--out"])
        .arg(out.join(name))
        .args(["--ros-args", "-r"])
        .arg(format!("__node:={name}"));
    Guard::spawn(name, &mut cmd)
}

/// Waits until `guard`'s log holds `text`.
fn wait_log(guard: &Guard, text: &str, timeout: Duration) {
    let start = Instant::now();
    while !guard.log().contains(text) {
        assert!(
            start.elapsed() < timeout,
            "no {text:?} within {timeout:?}:\n{}",
            guard.log()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn three_workers_train_maze_short_through_a_killed_and_a_late_worker() {
    require_private_netns();
    let dir = std::env::temp_dir().join(format!("auv_distributed_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = config(&dir);
    let domain = fresh_domain();
    let run = dir.join("learner");
    let mut cmd = ros_command(workspace_binary("ppo_train"), domain);
    cmd.args(["train", "--learner", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&run);
    let learner = Guard::spawn("ppo_train train --learner", &mut cmd);
    let w1 = worker("worker1", domain, &config, &dir);
    let w2 = worker("worker2", domain, &config, &dir);
    let w3 = worker("worker3", domain, &config, &dir);
    // A worker killed without warning, mid-run.
    wait_log(&learner, "iter 20/", Duration::from_secs(240));
    let killed = w3.kill();
    assert!(!killed.status.success());
    // A worker that joins late gets the current model from the transient-local topic.
    wait_log(&learner, "iter 60/", Duration::from_secs(240));
    let w4 = worker("worker4", domain, &config, &dir);
    let out = learner.wait(Duration::from_secs(600));
    assert!(out.status.success(), "{}", describe("learner", &out));
    for (name, w) in [("worker1", w1), ("worker2", w2), ("worker4", w4)] {
        let o = w.wait(Duration::from_secs(30));
        let text = describe(name, &o);
        assert!(o.status.success(), "{text}");
        assert!(text.contains("the learner finished its run"), "{text}");
        if name == "worker4" {
            let first = text
                .split("acting with model version ")
                .nth(1)
                .and_then(|s| s.split_whitespace().next())
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or_else(|| panic!("no model version in\n{text}"));
            assert!(
                first > 60,
                "the late worker started from version {first}\n{text}"
            );
        }
    }
    // The run evaluated its model on 100 held-out episodes. Whether PPO from one start
    // finds the way round maze_short's rock in this budget varies from run to run,
    // single-host or distributed (docs/distributed.md gives the runs), so the success
    // itself is reported, not asserted; that the updates moved the policy is.
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["episodes"], 100, "{eval}");
    eprintln!(
        "held-out success of the distributed model: {}",
        eval["success_rate"]
    );
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let kl = header
        .iter()
        .position(|h| *h == "losses/approx_kl")
        .unwrap();
    let moved = metrics
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(kl).and_then(|v| v.parse::<f64>().ok()) > Some(0.0))
        .count();
    assert!(
        moved >= 100,
        "only {moved} updates changed the policy:\n{metrics}"
    );
    // Every batch trained on once: the workers' taken rows are the run's env steps.
    let fleet: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("workers.json")).unwrap()).unwrap();
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let last = metrics.lines().last().unwrap();
    let env_steps: u64 = last.split(',').nth(1).unwrap().parse().unwrap();
    let workers = fleet["workers"].as_object().unwrap();
    assert_eq!(workers.len(), 4, "{fleet}");
    let taken: u64 = workers
        .values()
        .map(|w| w["accepted_rows"].as_u64().unwrap())
        .sum();
    assert_eq!(taken, env_steps, "{fleet}");
    let mut blocks: Vec<(u64, u64)> = workers
        .values()
        .map(|w| {
            (
                w["first_seed"].as_u64().unwrap(),
                w["seed_count"].as_u64().unwrap(),
            )
        })
        .collect();
    blocks.sort();
    for pair in blocks.windows(2) {
        assert!(
            pair[0].0 + pair[0].1 <= pair[1].0,
            "overlapping seeds {blocks:?}"
        );
    }
    let (first, count) = blocks[blocks.len() - 1];
    assert!(
        first + count <= 1 << 39,
        "seeds reach the validation range: {blocks:?}"
    );
    for w in workers.values() {
        assert_eq!(w["repeated"], 0, "{fleet}");
        assert_eq!(w["rejected"], 0, "{fleet}");
    }
    assert_eq!(fleet["unknown"], 0, "{fleet}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The run's `workers.json`, and the env steps of its last metrics row.
fn fleet_and_steps(run: &Path) -> (serde_json::Value, u64) {
    let fleet = std::fs::read_to_string(run.join("workers.json")).unwrap();
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let last = metrics.lines().last().unwrap();
    let steps = last.split(',').nth(1).unwrap().parse().unwrap();
    (serde_json::from_str(&fleet).unwrap(), steps)
}

/// Every batch taken was trained on once, and none was refused.
fn taken_once(fleet: &serde_json::Value, env_steps: u64) {
    let workers = fleet["workers"].as_object().unwrap();
    let taken: u64 = workers
        .values()
        .map(|w| w["accepted_rows"].as_u64().unwrap())
        .sum();
    assert_eq!(taken, env_steps, "{fleet}");
    for w in workers.values() {
        assert_eq!(w["repeated"], 0, "{fleet}");
        assert_eq!(w["rejected"], 0, "{fleet}");
    }
    assert_eq!(fleet["unknown"], 0, "{fleet}");
}

#[test]
fn workers_on_hosts_of_their_own_train_through_lossy_links() {
    require_private_netns();
    let dir = std::env::temp_dir().join(format!("auv_distributed_hosts_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = config(&dir);
    let bin_dir = workspace_binary("ppo_train").parent().unwrap().to_owned();
    let mut cmd = std::process::Command::new(repo_root().join("launch_scripts/distributed.sh"));
    cmd.env("AUV_BIN_DIR", &bin_dir)
        .args([
            "--workers",
            "3",
            "--loss",
            "20",
            "--total-steps",
            "30720",
            "--no-eval",
        ])
        .args(["--domain", &fresh_domain().to_string(), "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&dir);
    let out = Guard::spawn("distributed.sh", &mut cmd).wait(Duration::from_secs(300));
    let text = describe("distributed.sh", &out);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("learner at 198.18.0.1, 3 worker host(s)"),
        "{text}"
    );
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("lossy links: nftables dropped "))
        .unwrap_or_else(|| panic!("no nftables counters in\n{text}"));
    let nums: Vec<f64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let (dropped, sent) = (nums[0], nums[1]);
    assert!(
        sent > 1000.0 && (0.15..0.25).contains(&(dropped / sent)),
        "{line}"
    );
    let (fleet, steps) = fleet_and_steps(&dir.join("learner"));
    assert_eq!(steps, 30720, "{text}");
    assert_eq!(fleet["workers"].as_object().unwrap().len(), 3, "{fleet}");
    taken_once(&fleet, steps);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_learner_resumed_from_its_checkpoint_picks_its_workers_up_again() {
    require_private_netns();
    let dir = std::env::temp_dir().join(format!("auv_distributed_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = config(&dir);
    let domain = fresh_domain();
    let run = dir.join("learner");
    let learner = |resume: bool| {
        let mut cmd = ros_command(workspace_binary("ppo_train"), domain);
        cmd.args(["train", "--learner", "--no-eval", "--out"])
            .arg(&run);
        match resume {
            true => cmd.arg("--resume"),
            false => cmd
                .args(["--total-steps", "61440", "--config"])
                .arg(&config),
        };
        Guard::spawn("ppo_train train --learner", &mut cmd)
    };
    let first = learner(false);
    let w1 = worker("worker1", domain, &config, &dir);
    let w2 = worker("worker2", domain, &config, &dir);
    let w3 = worker("worker3", domain, &config, &dir);
    wait_log(&first, "iter 8/", Duration::from_secs(240));
    let stopped = first.interrupt(Duration::from_secs(30));
    let text = describe("the first learner", &stopped);
    assert!(stopped.status.success(), "{text}");
    assert!(text.contains("interrupted at update"), "{text}");
    let (before, _) = fleet_and_steps(&run);
    let out = learner(true).wait(Duration::from_secs(300));
    assert!(
        out.status.success(),
        "{}",
        describe("the resumed learner", &out)
    );
    for (name, w) in [("worker1", w1), ("worker2", w2), ("worker3", w3)] {
        let o = w.wait(Duration::from_secs(30));
        let text = describe(name, &o);
        assert!(
            o.status.success() && text.contains("the learner finished its run"),
            "{text}"
        );
    }
    let (fleet, steps) = fleet_and_steps(&run);
    assert_eq!(steps, 61440);
    taken_once(&fleet, steps);
    // The same three worker runs, each trained on after the restart too.
    let workers = fleet["workers"].as_object().unwrap();
    assert_eq!(workers.len(), 3, "{fleet}");
    for (nonce, w) in workers {
        let earlier = before["workers"][nonce]["accepted"].as_u64().unwrap_or(0);
        assert!(
            w["accepted"].as_u64().unwrap() > earlier,
            "{nonce}: {before} then {fleet}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_policy_node_flies_the_models_a_learner_publishes_and_refuses_a_damaged_one() {
    use auv_msgs::auv::ModelChunk;
    use auv_policy::model_chunks::{CHUNK_BYTES, split};
    require_private_netns();
    let dir = std::env::temp_dir().join(format!("auv_distributed_feed_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let models = repo_root().join("nodes/policy/models");
    let model = dir.join("model.onnx");
    std::fs::copy(models.join("obstacle.onnx"), &model).unwrap();
    let domain = fresh_domain();
    let mut cmd = ros_command(workspace_binary("policy_node"), domain);
    cmd.args(["--ros-args", "-p"])
        .arg(format!("model:={}", model.display()))
        .args([
            "-p",
            "model_topic:=/train/model",
            "-p",
            "reload_check_s:=0.2",
        ]);
    let node = Guard::spawn("policy_node", &mut cmd);
    wait_log(&node, "replace", Duration::from_secs(60));
    let mut learner = auv_tests::harness::test_node("learner", domain);
    let publisher = learner
        .publisher::<ModelChunk>("/train/model", auv_runtime::qos::transient_local(8))
        .unwrap();
    let new = std::fs::read(models.join("obstacle_ideal.onnx")).unwrap();
    // Version 2 damaged in transit: its hash fails and the running model goes on.
    let mut damaged = split(2, &new, false, CHUNK_BYTES);
    damaged[0].data[100] ^= 0x40;
    for c in damaged {
        publisher.publish(c).unwrap();
    }
    wait_log(&node, "model version 2: SHA-256", Duration::from_secs(30));
    assert_eq!(
        std::fs::read(&model).unwrap(),
        std::fs::read(models.join("obstacle.onnx")).unwrap()
    );
    // Version 3 whole: written over the model file and reloaded.
    for c in split(3, &new, false, CHUNK_BYTES) {
        publisher.publish(c).unwrap();
    }
    wait_log(
        &node,
        "model version 3 from /train/model",
        Duration::from_secs(30),
    );
    wait_log(&node, "now in control", Duration::from_secs(30));
    assert_eq!(std::fs::read(&model).unwrap(), new);
    drop(learner);
    let _ = node.interrupt(Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&dir);
}
