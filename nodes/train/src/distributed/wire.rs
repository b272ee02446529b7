//! The distributed run's topics as the middleware carries them: who publishes what,
//! with which QoS. (The `ros` feature: the rest of [`crate::distributed`] knows no
//! DDS.)

use super::topics;
use auv_msgs::auv::{ExperienceBatch, ModelChunk, WorkerAssignment, WorkerHello};
use auv_runtime::{Publisher, RosNode, RuntimeError, Subscriber, qos};

/// Batches a reader or writer holds: a learner busy with an update for a few seconds
/// still finds every batch of a handful of workers waiting.
const EXPERIENCE_DEPTH: usize = 64;
/// Assignments a late worker finds: one per worker run, most recent first.
const ASSIGNMENT_DEPTH: usize = 256;
/// Chunks a worker's reader holds before it takes them.
const MODEL_READER_DEPTH: usize = 1024;

/// The writer history of models of `chunks` chunks: the current version and the one
/// before whole, so a late reader always finds one complete version.
fn model_writer_depth(chunks: usize) -> usize {
    2 * chunks + 2
}

/// The learner's ends.
pub struct LearnerEnds {
    pub model: Publisher<ModelChunk>,
    pub assignments: Publisher<WorkerAssignment>,
    pub hello: Subscriber<WorkerHello>,
    pub experience: Subscriber<ExperienceBatch>,
}

impl LearnerEnds {
    /// For models of `chunks` chunks each.
    pub fn new(node: &mut RosNode, chunks: usize) -> Result<LearnerEnds, RuntimeError> {
        Ok(LearnerEnds {
            model: node.publisher(
                topics::MODEL,
                qos::transient_local(model_writer_depth(chunks)),
            )?,
            assignments: node
                .publisher(topics::ASSIGNMENTS, qos::transient_local(ASSIGNMENT_DEPTH))?,
            hello: node.subscriber(topics::HELLO, qos::reliable(EXPERIENCE_DEPTH))?,
            experience: node.subscriber(topics::EXPERIENCE, qos::reliable(EXPERIENCE_DEPTH))?,
        })
    }
}

/// A rollout worker's ends.
pub struct WorkerEnds {
    pub model: Subscriber<ModelChunk>,
    pub assignments: Subscriber<WorkerAssignment>,
    pub hello: Publisher<WorkerHello>,
    pub experience: Publisher<ExperienceBatch>,
}

impl WorkerEnds {
    pub fn new(node: &mut RosNode) -> Result<WorkerEnds, RuntimeError> {
        Ok(WorkerEnds {
            model: node.subscriber(topics::MODEL, qos::transient_local(MODEL_READER_DEPTH))?,
            assignments: node
                .subscriber(topics::ASSIGNMENTS, qos::transient_local(ASSIGNMENT_DEPTH))?,
            hello: node.publisher(topics::HELLO, qos::reliable(10))?,
            experience: node.publisher(topics::EXPERIENCE, qos::reliable(EXPERIENCE_DEPTH))?,
        })
    }
}
