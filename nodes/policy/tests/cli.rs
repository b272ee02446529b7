//! `policy_node check`: every shipped model passes the contract check and is named
//! with its task, inputs and actions; a file that is no model fails, saying why.
//! `policy_node decide` on a bag: one decision per camera frame, and the centre line
//! a model with that input was given.

use std::path::PathBuf;
use std::process::Command;

mod models;
mod steps;

/// The shipped models' folder.
fn shipped_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

#[test]
fn check_passes_every_shipped_model_and_names_what_fails() {
    let shipped: Vec<PathBuf> = std::fs::read_dir(shipped_dir())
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
    let not_a_model = shipped_dir().join("obstacle.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_policy_node"))
        .arg("check")
        .arg(shipped_dir().join("obstacle.onnx"))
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
        shipped_dir().join("pipeline.onnx").into(),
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
        assert!(r.get("centre_line").is_none(), "a frame-only model: {r}");
    }
}

/// A model with the centre-line input: each decision says which centre line the
/// node's extraction gave it (the bag follows a straight pipe, nearly along the
/// camera's vertical), in the JSON and in the table.
#[test]
fn decide_says_which_centre_line_a_model_with_that_input_was_given() {
    let bag = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bags/pipeline_straight");
    let model = models::path("pipeline_cnn_lstm_centre_line.onnx");
    let rows = steps::decide_json(&["--model".into(), model.clone().into(), bag.clone().into()]);
    let rows = rows.as_array().unwrap();
    let lines: Vec<_> = rows.iter().map(|r| &r["centre_line"]).collect();
    let found: Vec<_> = lines.iter().filter(|c| c["detected"] == true).collect();
    assert!(
        found.len() * 10 >= rows.len() * 9,
        "found in {} of {} frames",
        found.len(),
        rows.len()
    );
    for c in &found {
        let angle = c["angle_deg"].as_f64().unwrap();
        assert!(
            angle.abs() < 30.0 && c["offset_px"].as_f64().unwrap().is_finite(),
            "{c}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_policy_node"))
        .arg("decide")
        .arg("--model")
        .arg(&model)
        .arg(&bag)
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        table
            .lines()
            .next()
            .unwrap()
            .ends_with("centre line it was given"),
        "{table}"
    );
    assert!(
        table.contains(" deg, ") && table.contains(" px from the centre"),
        "{table}"
    );
}
