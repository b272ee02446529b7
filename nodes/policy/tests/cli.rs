//! `policy_node check`: every shipped model passes the contract check and is named
//! with its task, inputs and actions; a file that is no model fails, saying why.

use std::path::PathBuf;
use std::process::Command;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

#[test]
fn check_passes_every_shipped_model_and_names_what_fails() {
    let shipped: Vec<PathBuf> = std::fs::read_dir(models())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "onnx"))
        .collect();
    assert!(shipped.len() >= 4, "{shipped:?}");
    let out = Command::new(env!("CARGO_BIN_EXE_policy_node"))
        .arg("check")
        .args(&shipped)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.matches(": ok: ").count(), shipped.len(), "{stdout}");
    assert!(
        stdout.contains("(pipeline task, LSTM state") && stdout.contains("actions surge, yaw"),
        "{stdout}"
    );
    let not_a_model = models().join("obstacle.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_policy_node"))
        .arg("check")
        .arg(models().join("obstacle.onnx"))
        .arg(&not_a_model)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("obstacle.yaml: not an ONNX model"),
        "{stderr}"
    );
    assert!(stderr.contains("1 of 2 models cannot run"), "{stderr}");
}
