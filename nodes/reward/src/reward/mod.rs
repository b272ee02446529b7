//! The two tasks' shaped rewards (paper eq. 5-7): pure functions of one control
//! step's inputs plus a little episode state, shared by reward_node and the trainer.

pub mod approach;
pub mod obstacle;
pub mod pipeline;

use auv_msgs::auv::{Reward, RewardTerm};
use auv_msgs::std_msgs::Header;
use thiserror::Error;

/// One named term of a reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    pub name: &'static str,
    pub value: f64,
}

/// A step's reward: the total and the terms it is the sum of, in computation order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Terms {
    pub total: f64,
    pub terms: Vec<Term>,
}

impl Terms {
    fn of(terms: Vec<Term>) -> Terms {
        Terms {
            total: terms.iter().map(|t| t.value).sum(),
            terms,
        }
    }

    /// The value of a named term, if present.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.terms.iter().find(|t| t.name == name).map(|t| t.value)
    }

    /// The `auv_msgs/Reward` message.
    pub fn to_msg(&self, header: Header) -> Reward {
        Reward {
            header,
            total: self.total,
            terms: self
                .terms
                .iter()
                .map(|t| RewardTerm {
                    name: t.name.to_owned(),
                    value: t.value,
                })
                .collect(),
        }
    }
}

/// An input no reward can be computed from.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    #[error("{what} is {value} (must be finite)")]
    NotFinite { what: &'static str, value: f64 },
    #[error("sonar scan has no ranges")]
    NoRanges,
}

/// Checks that a named input is finite.
pub(crate) fn finite(what: &'static str, value: f64) -> Result<f64, InputError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(InputError::NotFinite { what, value })
    }
}

/// A weight out of range, named as in the parameter file.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{section}.{name} = {value}: must be finite{extra}")]
pub struct WeightError {
    pub section: &'static str,
    pub name: &'static str,
    pub value: f64,
    pub extra: &'static str,
}

/// Checks named weights: all finite, and those in `non_negative` at least 0.
pub(crate) fn check_weights(
    section: &'static str,
    weights: &[(&'static str, f64)],
    non_negative: &[&'static str],
) -> Result<(), WeightError> {
    for &(name, value) in weights {
        let negative = non_negative.contains(&name) && value < 0.0;
        if !value.is_finite() || negative {
            return Err(WeightError {
                section,
                name,
                value,
                extra: if non_negative.contains(&name) {
                    " and >= 0"
                } else {
                    ""
                },
            });
        }
    }
    Ok(())
}
