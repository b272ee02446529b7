//! launch_scripts/replay.sh on a sample bag: its recorded sonar, twist, IMU and events
//! drive reward_node and policy_node again; with the reward weights it was recorded
//! with, every episode's replayed return and outcome equal the recorded ones, and the
//! replayed bag holds a decision and a reward per recorded one.

use auv_tests::harness::{Guard, describe, fresh_domain, repo_root, workspace_binary};
use std::process::Command;
use std::time::Duration;

#[test]
fn replaying_a_bag_with_its_own_settings_gives_its_returns_again() {
    let out_dir = std::env::temp_dir().join(format!("auv_replay_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let bin_dir = workspace_binary("bag_play").parent().unwrap().to_owned();
    let mut cmd = Command::new(repo_root().join("launch_scripts/replay.sh"));
    cmd.env("AUV_BIN_DIR", bin_dir)
        .arg(repo_root().join("bags/obstacle_stochastic"))
        .arg("--out")
        .arg(&out_dir)
        .arg("--domain")
        .arg(fresh_domain().to_string());
    let out = Guard::spawn("replay.sh", &mut cmd).wait(Duration::from_secs(180));
    assert!(out.status.success(), "{}", describe("replay.sh", &out));
    let summary = std::fs::read_to_string(out_dir.join("summary.txt")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert_eq!(lines.len(), 4, "{summary}");
    for pair in lines.chunks(2) {
        let recorded = pair[0].strip_prefix("recorded ").unwrap();
        let replayed = pair[1].strip_prefix("replayed ").unwrap();
        assert_eq!(recorded, replayed, "{summary}");
    }
    assert!(lines[0].contains("episode 0: done") && lines[2].contains("episode 1: collision"));
    for k in 0..2 {
        assert!(out_dir.join(format!("replayed_{k}.png")).exists());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(", 0 dropped,"), "{stdout}");
    let _ = std::fs::remove_dir_all(&out_dir);
}
