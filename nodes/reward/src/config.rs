//! Everything the reward node and the trainer tune, in one value: the extractor, the
//! pipeline reward and the obstacle reward, as the YAML sections `extractor`,
//! `pipeline` and `obstacle`, or as dotted keys (`obstacle.arrival_bonus`) that the
//! node exposes one for one as ROS parameters.

use crate::extractor::{ExtractorParams, ParamError};
use crate::reward::WeightError;
use crate::reward::obstacle::ObstacleRewardParams;
use crate::reward::pipeline::PipelineRewardParams;
use serde::{Deserialize, Serialize};
use serde_yaml_ng::Value;
use thiserror::Error;

/// The reward settings of both tasks.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    pub extractor: ExtractorParams,
    pub pipeline: PipelineRewardParams,
    pub obstacle: ObstacleRewardParams,
}

/// A setting that cannot be applied.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("unknown reward setting `{0}` (known: {1})")]
    UnknownKey(String, String),
    #[error("reward setting `{key}`: {source}")]
    Invalid {
        key: String,
        #[source]
        source: serde_yaml_ng::Error,
    },
    #[error(transparent)]
    Extractor(#[from] ParamError),
    #[error(transparent)]
    Weight(#[from] WeightError),
}

impl RewardConfig {
    /// Every setting as (`section.name`, default value), in declaration order.
    pub fn keys() -> Vec<(String, Value)> {
        let value = serde_yaml_ng::to_value(RewardConfig::default()).expect("plain data");
        let mut keys = Vec::new();
        if let Value::Mapping(sections) = value {
            for (section, fields) in sections {
                let (Value::String(section), Value::Mapping(fields)) = (section, fields) else {
                    continue;
                };
                for (name, v) in fields {
                    if let Value::String(name) = name {
                        keys.push((format!("{section}.{name}"), v));
                    }
                }
            }
        }
        keys
    }

    /// Sets one dotted key to `value` (checked by type, not yet by range).
    pub fn set(&mut self, key: &str, value: Value) -> Result<(), ConfigError> {
        let known = || {
            Self::keys()
                .into_iter()
                .map(|k| k.0)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (section, name) = key
            .split_once('.')
            .ok_or_else(|| ConfigError::UnknownKey(key.to_owned(), known()))?;
        if !Self::keys().iter().any(|(k, _)| k == key) {
            return Err(ConfigError::UnknownKey(key.to_owned(), known()));
        }
        let mut tree = serde_yaml_ng::to_value(&*self).expect("plain data");
        tree[section][name] = value;
        *self = serde_yaml_ng::from_value(tree).map_err(|source| ConfigError::Invalid {
            key: key.to_owned(),
            source,
        })?;
        Ok(())
    }

    /// Every range check of every section.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.extractor.validate()?;
        self.pipeline.validate()?;
        self.obstacle.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_set_and_validate() {
        let keys = RewardConfig::keys();
        let names: Vec<&str> = keys.iter().map(|k| k.0.as_str()).collect();
        assert!(names.contains(&"extractor.canny_low"));
        assert!(names.contains(&"pipeline.lost_frames"));
        assert!(names.contains(&"obstacle.arrival_bonus"));
        assert_eq!(keys.len(), 20 + 2 + 12);
        let mut c = RewardConfig::default();
        c.set("obstacle.arrival_bonus", Value::from(5.0)).unwrap();
        c.set(
            "extractor.grey_weights",
            serde_yaml_ng::from_str("[0.3, 0.6, 0.1]").unwrap(),
        )
        .unwrap();
        assert_eq!(c.obstacle.arrival_bonus, 5.0);
        assert_eq!(c.extractor.grey_weights, [0.3, 0.6, 0.1]);
        c.validate().unwrap();
        let err = c.set("obstacle.bonus", Value::from(1.0)).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("unknown reward setting `obstacle.bonus`")
        );
        let err = c
            .set("pipeline.lost_frames", Value::from("many"))
            .unwrap_err();
        assert!(err.to_string().contains("pipeline.lost_frames"), "{err}");
        c.set("extractor.blur_ksize", Value::from(4)).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("blur_ksize"));
        let mut c = RewardConfig::default();
        c.set("obstacle.approach_per_m", Value::from(2.0)).unwrap();
        c.validate().unwrap();
        c.set("obstacle.approach_per_m", Value::from(-2.0)).unwrap();
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("approach_per_m")
        );
    }
}
