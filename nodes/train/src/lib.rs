//! Training: PPO with shared encoders (paper eq. 2-4, Fig. 2) over online rollouts of
//! the same simulator, sensor, reward and encoder crates the nodes run, in-process and
//! on all cores; ONNX export per the policy node's contract; evaluation of the
//! exported file the way the vehicle runs it.

pub mod compute;
pub mod config;
pub mod demonstrations;
pub mod distributed;
pub mod env;
pub mod eval;
pub mod import;
pub mod lstm_net;
pub mod net;
pub mod normalize;
pub mod offline;
pub mod onnx;
pub mod pilot;
pub mod pipeline_env;
pub mod pipeline_eval;
pub mod plain_net;
pub mod plot;
pub mod ppo;
pub mod recurrent;
pub mod replay;
pub mod rollout;
pub mod trainer;
pub mod update;

pub use config::TrainConfig;
pub use trainer::{Metrics, Trainer};
