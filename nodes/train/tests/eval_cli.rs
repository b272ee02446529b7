//! `ppo_train eval --navigation`: the same held-out episodes flown with the exact
//! state and with the vehicle file's navigation noise, as the README's comparison
//! of ideal against noisy navigation runs them.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `ppo_train eval` of the shipped obstacle model on two maze_simple episodes; the
/// JSON report's mean return, or the process's stderr when it fails.
fn mean_return(extra: &[&str]) -> Result<f64, String> {
    let r = root();
    let out = Command::new(env!("CARGO_BIN_EXE_ppo_train"))
        .arg("eval")
        .arg(r.join("nodes/policy/models/obstacle.onnx"))
        .arg("--scenario")
        .arg(r.join("scenarios/maze_simple.yaml"))
        .args(["--episodes", "2", "--json"])
        .args(extra)
        .output()
        .unwrap();
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    Ok(report["mean_return"].as_f64().unwrap())
}

#[test]
fn navigation_picks_ideal_or_noisy_sensors_for_the_same_episodes() {
    let default = mean_return(&[]).unwrap();
    let ideal = mean_return(&["--navigation", "ideal"]).unwrap();
    let noisy = mean_return(&["--navigation", "vehicle"]).unwrap();
    assert_eq!(
        noisy, default,
        "maze_simple reads the vehicle's noisy navigation by default"
    );
    assert_ne!(noisy, ideal, "the noise models change what the policy sees");
    let err = mean_return(&["--navigation", "perfect"]).unwrap_err();
    assert!(
        err.contains("perfect") && err.contains("ideal") && err.contains("vehicle"),
        "{err}"
    );
}
