//! Training past one machine: rollout workers and a learner that talk over the ROS 2
//! middleware (`rollout_worker`, `ppo_train train --learner`). This module is the part
//! of it that knows no DDS: the learner's table of workers and their episode seeds ([`fleet`]),
//! rollouts as experience messages and back ([`experience`]), and a worker's
//! environments and model ([`worker`]). Models travel in chunks
//! ([`auv_policy::model_chunks`], which policy_node reads too). The binaries wire these
//! to topics.

pub mod experience;
pub mod fleet;
#[cfg(feature = "ros")]
pub mod wire;
pub mod worker;

/// Topics of a distributed run (absolute: one learner's run per ROS domain).
pub mod topics {
    /// auv_msgs/ModelChunk, learner -> workers (and policy_nodes), transient local.
    pub const MODEL: &str = "/train/model";
    /// auv_msgs/ExperienceBatch, workers -> learner.
    pub const EXPERIENCE: &str = "/train/experience";
    /// auv_msgs/WorkerHello, workers -> learner.
    pub const HELLO: &str = "/train/hello";
    /// auv_msgs/WorkerAssignment, learner -> workers, transient local.
    pub const ASSIGNMENTS: &str = "/train/assignments";
}
