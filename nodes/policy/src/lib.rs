//! The PPO policy as the vehicle runs it: observation encoders shared with the
//! trainer ([`encoder`], with the pipe's centre line a pipeline model may take:
//! [`centre_input`]), the ONNX model contract checked at load ([`contract`],
//! docs/policy_contract.md), tract inference with a plan built once ([`model`]), and
//! the Gaussian policy's decision and action mapping ([`decision`]), the motion input
//! from the navigation messages ([`navigation`]), the onboard planner whose heading a
//! beacon model may take ([`planner`]), the node's rules
//! of which inputs a decision uses and when it holds zero thrust ([`core`]), and the
//! safety layer between its decisions and the thrusters ([`safety`]). Pure:
//! policy_node only moves messages between DDS and [`core::PolicyCore`].

pub mod centre_input;
pub mod contract;
pub mod core;
pub mod decision;
pub mod encoder;
pub mod model;
pub mod model_chunks;
pub mod navigation;
pub mod planner;
pub mod runner;
pub mod safety;
pub mod target;
pub mod velocity_request;

pub use contract::{ContractError, ModelMeta, Task};
pub use decision::{Decision, Mode, Sampler};
pub use encoder::{Guidance, Motion, ObstacleEncoder, PipelineEncoder};
pub use model::{Model, ModelError, Outputs, Recurrent};
pub use runner::{Observation, Runner, Step, StepError};
pub use target::{Retarget, Target};
