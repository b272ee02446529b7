//! `policy_node check`: every shipped model passes the contract check and is named
//! with its task, inputs and actions; a file that is no model fails, saying why.
//! `policy_node decide` on a bag: one decision per camera frame.

use std::path::PathBuf;
use std::process::Command;

mod steps;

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

#[test]
fn decide_reads_a_bags_camera_frames_one_decision_each() {
    let bag = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bags/pipeline_straight");
    let mut frames = 0;
    auv_bag::BagReader::open(&bag)
        .unwrap()
        .read(|m| {
            frames += usize::from(m.topic().ends_with("camera/image_raw"));
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
    let rows = steps::decide_json(&[
        "--model".into(),
        models().join("pipeline.onnx").into(),
        bag.clone().into(),
    ]);
    let rows = rows.as_array().unwrap();
    assert!(frames > 0);
    assert_eq!(rows.len(), frames);
    for r in rows {
        let setpoints = r["setpoints"].as_array().unwrap();
        assert_eq!(setpoints.len(), 5, "{r}");
        assert!(
            setpoints.iter().all(|v| v.as_f64().unwrap().abs() <= 1.0),
            "{r}"
        );
    }
}
