//! `ppo_train eval --navigation`: the same held-out episodes flown with the exact
//! state and with the vehicle file's navigation noise, as the README's comparison
//! of ideal against noisy navigation runs them; `--appearance`: a pipeline model
//! flown under another camera look.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `ppo_train eval` of the shipped obstacle model on two maze_simple episodes; the
/// JSON report's mean return, or the process's stderr when it fails.
fn mean_return(extra: &[&str]) -> Result<f64, String> {
    eval("obstacle.onnx", "maze_simple.yaml", 2, extra)
}

/// `ppo_train eval` of a shipped `model` on `episodes` episodes of `scenario`.
fn eval(model: &str, scenario: &str, episodes: u32, extra: &[&str]) -> Result<f64, String> {
    let r = root();
    let out = Command::new(env!("CARGO_BIN_EXE_ppo_train"))
        .arg("eval")
        .arg(r.join("nodes/policy/models").join(model))
        .arg("--scenario")
        .arg(r.join("scenarios").join(scenario))
        .args(["--episodes", &episodes.to_string(), "--json"])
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

#[test]
fn appearance_flies_a_pipeline_model_under_another_camera_look() {
    let fly = |extra: &[&str]| eval("pipeline.onnx", "pipeline_straight.yaml", 1, extra);
    let plain = fly(&[]).unwrap();
    let tilted = fly(&["--appearance", "mount_error.roll_deg=25"]).unwrap();
    assert_ne!(
        plain, tilted,
        "a rolled camera changes what the policy sees"
    );
    let err = fly(&["--appearance", "mount_error.roll_deg=45"]).unwrap_err();
    assert!(
        err.contains("--appearance mount_error.roll_deg=45")
            && err.contains("appearance.mount_error.roll_deg: must be in [-30, 30]"),
        "{err}"
    );
    let err = mean_return(&["--appearance", "vignetting=0.3"]).unwrap_err();
    assert!(err.contains("--appearance is for pipeline models"), "{err}");
}
