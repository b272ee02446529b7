//! launch_scripts/replay.sh on the sample bags: their recorded sensor streams, twist, IMU
//! and events drive reward_node and policy_node again over DDS, and (`--in-process`)
//! the same nodes' cores with no DDS. With the settings a bag was recorded with, every
//! episode's replayed return and outcome equal the recorded ones, and the in-process
//! replay publishes what the DDS replay published: the same decisions, actions and
//! rewards at the same stamps.

use auv_msgs::auv::{PolicyStep, Reward};
use auv_tests::harness::{Guard, describe, fresh_domain, repo_root, workspace_binary};
use auv_tests::tracks::messages;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

/// replay.sh on `bag` (a folder of bags/) into a fresh folder, with `args`.
fn replay(bag: &str, label: &str, args: &[&str]) -> (Output, PathBuf) {
    let out_dir = std::env::temp_dir().join(format!("auv_replay_{label}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let bin_dir = workspace_binary("bag_play").parent().unwrap().to_owned();
    let mut cmd = Command::new(repo_root().join("launch_scripts/replay.sh"));
    cmd.env("AUV_BIN_DIR", bin_dir)
        .arg(repo_root().join("bags").join(bag))
        .arg("--out")
        .arg(&out_dir)
        .arg("--domain")
        .arg(fresh_domain().to_string())
        .args(args);
    let out = Guard::spawn("replay.sh", &mut cmd).wait(Duration::from_secs(180));
    (out, out_dir)
}

/// The summary's (recorded, replayed) bag_report lines of each episode.
fn summary(out: &Output, dir: &Path) -> Vec<(String, String)> {
    assert!(out.status.success(), "{}", describe("replay.sh", out));
    let text = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        !lines.is_empty() && lines.len().is_multiple_of(2),
        "summary.txt:\n{text}"
    );
    lines
        .chunks(2)
        .map(|pair| {
            let recorded = pair[0].strip_prefix("recorded ").unwrap();
            let replayed = pair[1].strip_prefix("replayed ").unwrap();
            (recorded.to_owned(), replayed.to_owned())
        })
        .collect()
}

/// The replayed bag of one replay equals that of another: the same decisions (stamp,
/// observation, action, log-probability, value) and the same rewards, to 1e-9.
fn assert_same_outputs(dds: &Path, in_process: &Path) {
    let (a, b) = (dds.join("bag"), in_process.join("bag"));
    let (steps_a, steps_b) = (messages::<PolicyStep>(&a), messages::<PolicyStep>(&b));
    assert!(!steps_a.is_empty(), "the DDS replay made no decision");
    assert_eq!(
        steps_a.len(),
        steps_b.len(),
        "decisions, DDS and in-process"
    );
    for (x, y) in steps_a.iter().zip(&steps_b) {
        assert_eq!(x.header.stamp, y.header.stamp);
        let close = |p: &[f32], q: &[f32]| {
            p.len() == q.len()
                && p.iter()
                    .zip(q)
                    .all(|(u, v)| (f64::from(*u) - f64::from(*v)).abs() <= 1e-9)
        };
        assert!(
            close(&x.action, &y.action) && close(&x.observation, &y.observation),
            "decision at {:?}: DDS {:?}, in-process {:?}",
            x.header.stamp,
            x.action,
            y.action
        );
        assert!(close(&[x.log_prob, x.value], &[y.log_prob, y.value]));
    }
    let (rewards_a, rewards_b) = (messages::<Reward>(&a), messages::<Reward>(&b));
    assert!(!rewards_a.is_empty(), "the DDS replay gave no reward");
    assert_eq!(
        rewards_a.len(),
        rewards_b.len(),
        "rewards, DDS and in-process"
    );
    for (x, y) in rewards_a.iter().zip(&rewards_b) {
        assert_eq!(x.header.stamp, y.header.stamp);
        assert!((x.total - y.total).abs() <= 1e-9, "{x:?} against {y:?}");
    }
}

#[test]
fn replaying_a_bag_with_its_own_settings_gives_its_returns_again() {
    // The bag was recorded with the obstacle model's stage 1 (then the shipped one).
    let model = repo_root().join("nodes/policy/models/obstacle_ideal.onnx");
    let model = ["--model", model.to_str().unwrap()];
    let (out, dds) = replay("obstacle_stochastic", "dds", &model);
    let episodes = summary(&out, &dds);
    assert_eq!(episodes.len(), 2, "{episodes:?}");
    for (recorded, replayed) in &episodes {
        assert_eq!(recorded, replayed);
    }
    assert!(
        episodes[0].0.contains("episode 0: done") && episodes[1].0.contains("episode 1: collision")
    );
    for k in 0..2 {
        assert!(dds.join(format!("replayed_{k}.png")).exists());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(", 0 dropped,"), "{stdout}");

    let (out, in_process) = replay(
        "obstacle_stochastic",
        "in_process",
        &[model[0], model[1], "--in-process"],
    );
    assert_eq!(summary(&out, &in_process), episodes);
    assert_same_outputs(&dds, &in_process);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("bag_replay: wrote"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dds);
    let _ = std::fs::remove_dir_all(&in_process);
}

#[test]
fn a_camera_bag_replays_the_same_in_process_as_over_dds() {
    let params = repo_root().join("launch_scripts/params/pipeline_following.yaml");
    let params = ["--params", params.to_str().unwrap()];
    let (out, dds) = replay("pipeline_straight", "camera_dds", &params);
    let dds_summary = summary(&out, &dds);
    let (out, in_process) = replay(
        "pipeline_straight",
        "camera_in_process",
        &[params[0], params[1], "--in-process"],
    );
    assert_eq!(summary(&out, &in_process), dds_summary);
    assert_same_outputs(&dds, &in_process);
    let _ = std::fs::remove_dir_all(&dds);
    let _ = std::fs::remove_dir_all(&in_process);
}

#[test]
fn a_bag_without_sonar_or_camera_is_refused_by_name() {
    let (out, dir) = replay("obstacle_maze_simple", "no_sensor", &["--in-process"]);
    assert!(!out.status.success(), "{}", describe("replay.sh", &out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("has neither /girona500/sonar/scan nor /girona500/camera/image_raw"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
