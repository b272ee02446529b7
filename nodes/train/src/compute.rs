//! Where training's tensors live: the CPU (burn's flex backend: the default, and the
//! path the tests run) or, in a build with the `cuda` feature, an NVIDIA GPU through
//! burn's CUDA backend. The choice is the config's `device` (`ppo_train train
//! --device`); nothing else changes between the two.

use burn::prelude::Device;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// A training device: `cpu`, `cuda` (GPU 0) or `cuda:N`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Compute {
    #[default]
    Cpu,
    Cuda(usize),
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ComputeError {
    #[error("device {0:?} is not one of cpu, cuda or cuda:N (N the GPU's index)")]
    Unknown(String),
    #[error(
        "device {0}: this build has no CUDA backend; build with `cargo build --release -p auv_train --features cuda` (launch_scripts/bench_gpu.sh does, and measures the GPU)"
    )]
    NotBuilt(Compute),
}

impl FromStr for Compute {
    type Err = ComputeError;

    fn from_str(s: &str) -> Result<Compute, ComputeError> {
        match s {
            "cpu" => Ok(Compute::Cpu),
            "cuda" => Ok(Compute::Cuda(0)),
            _ => s
                .strip_prefix("cuda:")
                .and_then(|n| n.parse().ok())
                .map(Compute::Cuda)
                .ok_or_else(|| ComputeError::Unknown(s.to_string())),
        }
    }
}

impl fmt::Display for Compute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Compute::Cpu => write!(f, "cpu"),
            Compute::Cuda(n) => write!(f, "cuda:{n}"),
        }
    }
}

impl Serialize for Compute {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Compute {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Compute, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

impl Compute {
    /// The device the network is updated on (with autodiff); its `inner()` samples
    /// the rollouts.
    pub fn device(self) -> Result<Device, ComputeError> {
        match self {
            Compute::Cpu => Ok(Device::flex().autodiff()),
            #[cfg(feature = "cuda")]
            Compute::Cuda(n) => Ok(Device::cuda(n).autodiff()),
            #[cfg(not(feature = "cuda"))]
            Compute::Cuda(_) => Err(ComputeError::NotBuilt(self)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print_back() {
        for (text, want) in [
            ("cpu", Compute::Cpu),
            ("cuda", Compute::Cuda(0)),
            ("cuda:1", Compute::Cuda(1)),
        ] {
            let got: Compute = text.parse().unwrap();
            assert_eq!(got, want);
            assert_eq!(got.to_string().parse::<Compute>().unwrap(), want);
        }
        for bad in ["gpu", "cuda:", "cuda:x", "CPU"] {
            assert_eq!(
                bad.parse::<Compute>(),
                Err(ComputeError::Unknown(bad.to_string()))
            );
        }
    }

    #[test]
    fn the_cpu_is_always_there() {
        assert!(Compute::Cpu.device().unwrap().is_autodiff());
        #[cfg(not(feature = "cuda"))]
        assert!(
            Compute::Cuda(0)
                .device()
                .unwrap_err()
                .to_string()
                .contains("--features cuda")
        );
    }
}
