//! bag_replay: a recorded bag's inputs through policy_node's and reward_node's cores
//! in-process (no DDS, no simulator), writing what the nodes would publish to a new
//! bag; `launch_scripts/replay.sh --in-process` runs it and reports like the DDS replay.

use anyhow::{Context, Result, bail};
use auv_policy::Mode;
use auv_reward::RewardConfig;
use auv_train::replay::{ReplaySettings, replay};
use clap::{Arg, value_parser};
use serde_yaml_ng::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn cli() -> clap::Command {
    clap::Command::new("bag_replay")
        .about("Replays a bag's sonar or camera, twist, IMU and episode events through the policy and reward nodes' rules in-process, and writes what they publish to a new bag")
        .arg(Arg::new("bag").required(true).value_parser(value_parser!(PathBuf)).help("a bag of the graph (bag_record -a, or obstacle_avoidance.sh --record)"))
        .arg(Arg::new("model").long("model").required(true).value_parser(value_parser!(PathBuf)).help("policy model (ONNX, docs/policy_contract.md)"))
        .arg(Arg::new("out").long("out").required(true).value_parser(value_parser!(PathBuf)).help("the bag to write (a new or empty folder)"))
        .arg(Arg::new("params").long("params").value_parser(value_parser!(PathBuf)).help("node parameters, ROS 2 params-file YAML (the policy_node and reward_node sections are read)"))
}

/// The `ros__parameters` of the section of `file` for `node` (`/ns/node`, `node` or
/// `/**`, later sections winning), as (name, value) pairs.
fn section(file: &Value, node: &str, path: &Path) -> Result<Vec<(String, Value)>> {
    let Value::Mapping(top) = file else {
        bail!(
            "{}: not a params file (a mapping of node names)",
            path.display()
        );
    };
    let mut out = Vec::new();
    for (name, body) in top {
        let name = name.as_str().unwrap_or_default();
        let applies = name == "/**" || name.rsplit('/').next() == Some(node);
        if !applies {
            continue;
        }
        let Some(Value::Mapping(params)) = body.get("ros__parameters") else {
            bail!("{}: section {name} has no ros__parameters", path.display());
        };
        for (k, v) in params {
            out.push((k.as_str().unwrap_or_default().to_owned(), v.clone()));
        }
    }
    Ok(out)
}

fn seconds(v: &Value, name: &str) -> Result<Duration> {
    v.as_f64()
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map(Duration::from_secs_f64)
        .with_context(|| format!("parameter `{name}` = {v:?}: a duration of at least 0 s"))
}

fn settings(model: PathBuf, params: Option<&Path>) -> Result<ReplaySettings> {
    let file = match params {
        Some(p) => serde_yaml_ng::from_str(
            &std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
        )
        .with_context(|| format!("{}: not YAML", p.display()))?,
        None => Value::Null,
    };
    let params = params.unwrap_or(Path::new(""));
    let mut s = ReplaySettings {
        model,
        mode: Mode::Deterministic,
        seed: 0,
        policy: auv_policy::core::Settings::default(),
        reward: auv_reward::core::Settings::default(),
        reward_config: RewardConfig::default(),
    };
    if file.is_null() {
        return Ok(s);
    }
    for (name, v) in section(&file, "policy_node", params)? {
        match name.as_str() {
            "input_timeout_s" => s.policy.input_timeout = seconds(&v, &name)?,
            "beacon_timeout_s" => s.policy.beacon_timeout = seconds(&v, &name)?,
            "sync_wait_s" => s.policy.sync_wait = seconds(&v, &name)?,
            "rate_hz" => {
                let hz = v.as_f64().filter(|h| h.is_finite() && *h > 0.0);
                let hz =
                    hz.with_context(|| format!("parameter `rate_hz` = {v:?}: a rate above 0 Hz"))?;
                s.policy.period = Duration::from_secs_f64(1.0 / hz);
            }
            "robot_name" => {
                s.policy.frame = format!("{}/base_link", v.as_str().unwrap_or("girona500"))
            }
            "mode" => {
                s.mode = match v.as_str() {
                    Some("deterministic") => Mode::Deterministic,
                    Some("stochastic") => Mode::Stochastic,
                    _ => bail!("parameter `mode` = {v:?}: expected deterministic or stochastic"),
                }
            }
            "seed" => {
                s.seed = v
                    .as_u64()
                    .with_context(|| format!("parameter `seed` = {v:?}"))?
            }
            // The file's, the reload and the clock are the DDS node's business.
            "model" | "reload_check_s" | "use_sim_time" => {}
            other => bail!(
                "{}: policy_node has no parameter `{other}`",
                params.display()
            ),
        }
    }
    for (name, v) in section(&file, "reward_node", params)? {
        match name.as_str() {
            "twist_timeout_s" => s.reward.twist_timeout = seconds(&v, &name)?,
            "sync_wait_s" => s.reward.sync_wait = seconds(&v, &name)?,
            "mode" | "debug_image" | "progress_period_s" | "use_sim_time" => {}
            key => s.reward_config.set(key, v)?,
        }
    }
    s.reward_config.validate().context("reward parameters")?;
    Ok(s)
}

fn main() -> Result<()> {
    let m = cli().get_matches();
    let bag = m.get_one::<PathBuf>("bag").cloned().unwrap_or_default();
    let out = m.get_one::<PathBuf>("out").cloned().unwrap_or_default();
    let model = m.get_one::<PathBuf>("model").cloned().unwrap_or_default();
    let s = settings(model, m.get_one::<PathBuf>("params").map(PathBuf::as_path))?;
    let r = replay(&bag, &s, &out)?;
    println!(
        "bag_replay: wrote {} ({} inputs, {} decisions, {} rewards in {:.3} s: {:.0} decisions/s; model loaded in {:.3} s)",
        out.display(),
        r.inputs,
        r.decisions,
        r.rewards,
        r.wall.as_secs_f64(),
        r.decisions as f64 / r.wall.as_secs_f64().max(1e-9),
        r.model_load.as_secs_f64()
    );
    Ok(())
}
