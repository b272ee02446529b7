//! `policy_node check MODEL.onnx...`: loads each model as the node does (decode, the
//! contract check of docs/policy_contract.md, tract's plan) and says what it is, or
//! why it cannot run; exits non-zero if any cannot. No DDS, so it also runs where the
//! middleware cannot (a new vehicle computer, a CPU emulator) before the first dive.

use anyhow::{Result, bail};
use auv_policy::Model;
use std::path::PathBuf;

const USAGE: &str = "usage: policy_node check MODEL.onnx...";

pub fn run(args: &[String]) -> Result<()> {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!(
            "{USAGE}\n\nLoads each model through the node's contract check and prints its task, inputs and actions."
        );
        return Ok(());
    }
    if let Some(flag) = args.iter().find(|a| a.starts_with("--")) {
        bail!("unknown option {flag}\n{USAGE}");
    }
    if args.is_empty() {
        bail!("no models given\n{USAGE}");
    }
    let mut failed = 0;
    for path in args.iter().map(PathBuf::from) {
        match Model::load(&path) {
            Ok(model) => {
                let m = model.meta();
                let inputs: Vec<String> = m
                    .inputs()
                    .into_iter()
                    .map(|(name, shape)| format!("{name} {shape:?}"))
                    .collect();
                let memory = match m.hidden {
                    0 => "feed-forward".to_owned(),
                    n => format!("LSTM state {n}"),
                };
                println!(
                    "{}: ok: {} ({} task, {memory}); inputs {}; actions {}",
                    path.display(),
                    model.id(),
                    m.task.name(),
                    inputs.join(", "),
                    m.action.names.join(", ")
                );
            }
            Err(e) => {
                failed += 1;
                eprintln!("{e}");
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} models cannot run", args.len());
    }
    Ok(())
}
