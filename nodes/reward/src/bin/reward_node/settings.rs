//! The reward settings as ROS parameters: one parameter per dotted key of
//! [`RewardConfig`] (`extractor.canny_low`, `obstacle.arrival_bonus`, ...), with the
//! library's defaults, read back into a validated config.

use anyhow::{Context, Result};
use auv_reward::RewardConfig;
use auv_runtime::{ParamSpec, ParameterValue, RosNode};
use serde_yaml_ng::Value;

/// A ROS parameter per setting.
pub fn params() -> Vec<ParamSpec> {
    RewardConfig::keys()
        .into_iter()
        .filter_map(|(key, default)| {
            let default = match default {
                Value::Bool(b) => ParameterValue::Boolean(b),
                Value::Number(n) if n.is_i64() || n.is_u64() => {
                    ParameterValue::Integer(n.as_i64().unwrap_or(i64::MAX))
                }
                Value::Number(n) => ParameterValue::Double(n.as_f64()?),
                Value::Sequence(s) => {
                    ParameterValue::DoubleArray(s.iter().filter_map(Value::as_f64).collect())
                }
                _ => return None,
            };
            // Declared once per process: the names live as long as the node.
            let name: &'static str = Box::leak(key.into_boxed_str());
            Some(ParamSpec::new(
                name,
                default,
                "reward setting (docs/reward.md)",
            ))
        })
        .collect()
}

/// The config the node's parameters describe.
pub fn from_node(node: &RosNode) -> Result<RewardConfig> {
    let mut config = RewardConfig::default();
    for (key, _) in RewardConfig::keys() {
        let value = match node.param(&key)? {
            ParameterValue::Boolean(b) => Value::from(b),
            ParameterValue::Integer(i) => Value::from(i),
            ParameterValue::Double(d) => Value::from(d),
            ParameterValue::DoubleArray(v) => {
                Value::Sequence(v.into_iter().map(Value::from).collect())
            }
            other => anyhow::bail!("parameter `{key}`: unexpected value {other:?}"),
        };
        config.set(&key, value)?;
    }
    config.validate().context("reward parameters")?;
    Ok(config)
}
