//! The record-and-train loop end to end (launch_scripts/record_and_train.sh on this
//! build's binaries, in the private network namespace), on COLA2's interface, so the
//! bags are what a Girona 500's recorder keeps (NavSts in, cola2_msgs/Setpoints out;
//! the trainer reads only policy/step, reward and episode/events, which both
//! interfaces publish alike, and tests/offline.rs trains on native bags): policy_node
//! samples a weak policy (20480 env steps of training: it collides with the rock
//! before the waypoint of scenarios/maze_short.yaml) through the graph while
//! bag_record records, ppo_train trains on each bag plus online rollouts, policy_node
//! hot-reloads each new model, and the final model succeeds where the start failed, on
//! held-out seeds.

use auv_tests::harness::{
    Guard, describe, fresh_domain, repo_root, require_private_netns, workspace_binary,
};
use std::process::Command;
use std::time::Duration;

/// The number after `field` in the summary line that starts with `name`, e.g. the
/// held-out success (percent) of "final model held-out: success 100.0%, ...".
fn held_out(summary: &str, name: &str, field: &str) -> f64 {
    let line = summary
        .lines()
        .find(|l| l.starts_with(name))
        .unwrap_or_else(|| panic!("no {name} line in\n{summary}"));
    line.split(field)
        .nth(1)
        .and_then(|s| s.split([',', '%']).next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no {field} in {line}"))
}

#[test]
fn the_record_and_train_loop_improves_a_weak_policy_from_cola2_bags() {
    require_private_netns();
    let root = repo_root();
    let out = std::env::temp_dir().join(format!("auv_record_and_train_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let bin_dir = workspace_binary("ppo_train")
        .parent()
        .expect("binary folder")
        .to_owned();
    let mut cmd = Command::new(root.join("launch_scripts/record_and_train.sh"));
    cmd.env("AUV_BIN_DIR", &bin_dir)
        .env("AUV_IN_NETNS", "1")
        .args(["--rounds", "3", "--episodes", "6", "--updates", "20"])
        .args(["--eval-episodes", "20", "--interface", "cola2", "--domain"])
        .arg(fresh_domain().to_string())
        .arg("--out")
        .arg(&out);
    let run = Guard::spawn("record_and_train.sh", &mut cmd).wait(Duration::from_secs(600));
    assert!(
        run.status.success(),
        "{}",
        describe("record_and_train.sh", &run)
    );
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    // Every round was recorded by the model trained in the round before, hot-reloaded.
    for round in [
        "round 0, the start model",
        "round 1, round-1",
        "round 2, round-2",
        "round 3, round-3",
    ] {
        assert!(summary.contains(round), "{round} missing:\n{summary}");
    }
    // Measured here on the native interface with record seeds 5000, 6000 and 7000:
    // 0 % -> 100 % held-out success each time (mean return -178 -> 35 to 43); on
    // COLA2's with seed 5000, 0 % -> 75 % (mean return -116 -> 20).
    let start = held_out(&summary, "start model", "success ");
    let last = held_out(&summary, "final model", "success ");
    assert!(
        last >= start + 50.0,
        "held-out success {start} % -> {last} %:\n{summary}"
    );
    let (start, last) = (
        held_out(&summary, "start model", "mean return "),
        held_out(&summary, "final model", "mean return "),
    );
    assert!(
        last > start,
        "held-out return {start} -> {last}:\n{summary}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}
