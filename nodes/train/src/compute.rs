//! Where training's tensors live: the CPU (burn's flex backend: the default, and the
//! path the tests run) or a GPU, through burn's wgpu backend on Vulkan (the `vulkan`
//! feature) or its CUDA backend (the `cuda` feature). The choice is the config's
//! `device` (`ppo_train train --device`); nothing else changes between them.

use burn::prelude::Device;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// A training device: `cpu`, `vulkan` / `vulkan:N` (the N-th discrete GPU), or
/// `cuda` / `cuda:N`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Compute {
    #[default]
    Cpu,
    Vulkan(usize),
    Cuda(usize),
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ComputeError {
    #[error("device {0:?} is not one of cpu, vulkan, vulkan:N, cuda or cuda:N (N the GPU's index)")]
    Unknown(String),
    #[error(
        "device {0}: this build has no {1} backend; build with `cargo build --release -p auv_train --features {1}` (launch_scripts/bench_gpu.sh does, and measures the GPU)"
    )]
    NotBuilt(Compute, &'static str),
    #[error("device {0}: no GPU answered; the backend said: {1}")]
    Unavailable(Compute, String),
}

impl FromStr for Compute {
    type Err = ComputeError;

    fn from_str(s: &str) -> Result<Compute, ComputeError> {
        let unknown = || ComputeError::Unknown(s.to_string());
        let (name, index) = match s.split_once(':') {
            Some((name, n)) => (name, n.parse().map_err(|_| unknown())?),
            None => (s, 0),
        };
        match name {
            "cpu" if index == 0 && !s.contains(':') => Ok(Compute::Cpu),
            "vulkan" => Ok(Compute::Vulkan(index)),
            "cuda" => Ok(Compute::Cuda(index)),
            _ => Err(unknown()),
        }
    }
}

impl fmt::Display for Compute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Compute::Cpu => write!(f, "cpu"),
            Compute::Vulkan(n) => write!(f, "vulkan:{n}"),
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
            #[cfg(feature = "vulkan")]
            Compute::Vulkan(n) => probed(
                self,
                Device::vulkan(burn::tensor::DeviceKind::DiscreteGpu(n)),
            ),
            #[cfg(not(feature = "vulkan"))]
            Compute::Vulkan(_) => Err(ComputeError::NotBuilt(self, "vulkan")),
            #[cfg(feature = "cuda")]
            Compute::Cuda(n) => probed(self, Device::cuda(n)),
            #[cfg(not(feature = "cuda"))]
            Compute::Cuda(_) => Err(ComputeError::NotBuilt(self, "cuda")),
        }
    }
}

/// `device` with autodiff once a first tensor made on it came back: a backend that
/// finds no GPU panics on its own thread, which would end training with a panic dump
/// at its first tensor; here it is an error that says what the backend said.
#[cfg(any(feature = "vulkan", feature = "cuda"))]
fn probed(compute: Compute, device: Device) -> Result<Device, ComputeError> {
    use std::sync::{Arc, Mutex};
    let said = Arc::new(Mutex::new(Vec::<String>::new()));
    let heard = Arc::clone(&said);
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text = payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        heard.lock().expect("not poisoned").push(text);
    }));
    let answered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        burn::prelude::Tensor::<1>::zeros([1], &device).into_data()
    }));
    std::panic::set_hook(previous);
    match answered {
        Ok(_) => Ok(device.autodiff()),
        Err(_) => {
            let said = said.lock().expect("not poisoned");
            let first = said
                .first()
                .map_or("nothing", |s| s.lines().next().unwrap_or(s));
            Err(ComputeError::Unavailable(compute, first.to_string()))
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
            ("vulkan", Compute::Vulkan(0)),
            ("vulkan:2", Compute::Vulkan(2)),
            ("cuda", Compute::Cuda(0)),
            ("cuda:1", Compute::Cuda(1)),
        ] {
            let got: Compute = text.parse().unwrap();
            assert_eq!(got, want);
            assert_eq!(got.to_string().parse::<Compute>().unwrap(), want);
        }
        for bad in ["gpu", "cuda:", "cuda:x", "CPU", "cpu:0", "vulkan:-1"] {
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
        #[cfg(not(feature = "vulkan"))]
        assert!(
            Compute::Vulkan(0)
                .device()
                .unwrap_err()
                .to_string()
                .contains("--features vulkan")
        );
    }
}
