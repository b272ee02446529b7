//! Our own messages (`msgs/msg/*.msg`, package `auv_msgs`).

use crate::ros_message;
use crate::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// One named term of a shaped reward.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardTerm {
    pub name: String,
    pub value: f64,
}
ros_message!(RewardTerm, "auv_msgs/msg/RewardTerm");

/// Reward of one control step with its named terms.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Reward {
    pub header: Header,
    pub total: f64,
    pub terms: Vec<RewardTerm>,
}
ros_message!(Reward, "auv_msgs/msg/Reward");

/// Pipeline centre line in Hough normal form (rho [px], theta [rad]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CenterLine {
    pub header: Header,
    pub detected: bool,
    pub rho: f64,
    pub theta: f64,
    pub distance_to_center: f64,
    pub num_lines: u32,
}
ros_message!(CenterLine, "auv_msgs/msg/CenterLine");

/// A change in episode state; `kind` is one of the associated constants.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeEvent {
    pub header: Header,
    pub kind: u8,
    pub waypoint_index: u32,
    pub episode_id: u32,
}
ros_message!(EpisodeEvent, "auv_msgs/msg/EpisodeEvent");

impl EpisodeEvent {
    pub const RESET: u8 = 0;
    pub const WAYPOINT_REACHED: u8 = 1;
    pub const COLLISION: u8 = 2;
    pub const TIMEOUT: u8 = 3;
    pub const PIPELINE_LOST: u8 = 4;
    pub const DONE: u8 = 5;

    /// Name of `kind` as in the `.msg` constants, or `None` for an unknown kind.
    pub fn kind_name(kind: u8) -> Option<&'static str> {
        [
            "RESET",
            "WAYPOINT_REACHED",
            "COLLISION",
            "TIMEOUT",
            "PIPELINE_LOST",
            "DONE",
        ]
        .get(kind as usize)
        .copied()
    }
}

/// One decision of the policy node, for recording and offline training.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PolicyStep {
    pub header: Header,
    pub observation: Vec<f32>,
    pub action: Vec<f32>,
    pub log_prob: f32,
    pub value: f32,
    pub model_id: String,
}
ros_message!(PolicyStep, "auv_msgs/msg/PolicyStep");

/// One piece of a model the learner publishes (`msg/ModelChunk.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelChunk {
    pub version: u64,
    pub run_finished: bool,
    pub sha256: String,
    pub size: u64,
    pub index: u32,
    pub count: u32,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(ModelChunk, "auv_msgs/msg/ModelChunk");

/// One rollout of a worker's environments (`msg/ExperienceBatch.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExperienceBatch {
    pub header: Header,
    pub worker: String,
    pub worker_nonce: u64,
    pub sequence: u64,
    pub model_version: u64,
    pub envs: u32,
    pub steps: u32,
    pub sensor: Vec<f32>,
    pub motion: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    pub next_values: Vec<f32>,
    pub ended: Vec<bool>,
    pub episode_seeds: Vec<u64>,
    #[serde(with = "serde_bytes")]
    pub episode_endings: Vec<u8>,
    pub episode_returns: Vec<f64>,
    pub episode_steps: Vec<u32>,
    pub episode_waypoints: Vec<u32>,
    pub episode_time_s: Vec<f64>,
    pub observed_rows: f64,
    pub sensor_mean: Vec<f64>,
    pub sensor_var: Vec<f64>,
    pub motion_mean: Vec<f64>,
    pub motion_var: Vec<f64>,
    pub mean_reward: f64,
}
ros_message!(ExperienceBatch, "auv_msgs/msg/ExperienceBatch");

/// A worker asking for episode seeds (`msg/WorkerHello.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WorkerHello {
    pub worker: String,
    pub nonce: u64,
    pub envs: u32,
}
ros_message!(WorkerHello, "auv_msgs/msg/WorkerHello");

/// The seeds a worker run may use (`msg/WorkerAssignment.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WorkerAssignment {
    pub worker: String,
    pub nonce: u64,
    pub first_seed: u64,
    pub seed_count: u64,
}
ros_message!(WorkerAssignment, "auv_msgs/msg/WorkerAssignment");
