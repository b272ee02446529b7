// Shared by the policy tests and the benchmark; each uses part of it.
#![allow(dead_code)]

//! The contract test models, made once per test process by
//! tests/python/make_policy_models.py in the test venv (onnx + onnxruntime), with
//! onnxruntime's outputs for fixed inputs.

use auv_tests::harness::{repo_root, venv_python};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The folder holding the models (made on first use).
pub fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("auv_policy_models_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = std::process::Command::new(venv_python())
            .arg(repo_root().join("tests/python/make_policy_models.py"))
            .arg(&dir)
            .args(["--seed", "7"])
            .output()
            .expect("run make_policy_models.py");
        assert!(
            out.status.success(),
            "make_policy_models.py failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

pub fn path(name: &str) -> PathBuf {
    dir().join(name)
}

/// reference.json.
pub fn reference() -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path("reference.json")).unwrap()).unwrap()
}

/// A flat f32 list of a reference entry.
pub fn floats(v: &serde_json::Value) -> Vec<f32> {
    v["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}
