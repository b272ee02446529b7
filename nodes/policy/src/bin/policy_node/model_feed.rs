//! `model_topic`: the models a distributed learner publishes (auv_msgs/ModelChunk, on
//! `/train/model`), put back together and checked (size, SHA-256), then written over
//! the `model` file by a rename. The reloader then loads it as it loads any new file:
//! contract check first, and a bad model is refused while the running one goes on.

use auv_msgs::auv::ModelChunk;
use auv_policy::model_chunks::Reassembly;
use auv_runtime::{RosNode, RuntimeError, Subscriber, qos};
use std::path::PathBuf;

/// Chunks the reader holds before the node takes them (a late joiner is sent the
/// current version and the one before).
const DEPTH: usize = 1024;

pub struct ModelFeed {
    sub: Subscriber<ModelChunk>,
    chunks: Reassembly,
    path: PathBuf,
}

impl ModelFeed {
    /// Models on `topic`, written to `path`; none when `topic` is empty.
    pub fn new(
        node: &mut RosNode,
        topic: &str,
        path: PathBuf,
    ) -> Result<Option<ModelFeed>, RuntimeError> {
        if topic.is_empty() {
            return Ok(None);
        }
        let sub = node.subscriber(topic, qos::transient_local(DEPTH))?;
        log::info!(
            "models published on {} replace {} (then reloaded)",
            sub.topic(),
            path.display()
        );
        Ok(Some(ModelFeed {
            sub,
            chunks: Reassembly::default(),
            path,
        }))
    }

    /// Takes what arrived; writes the newest whole model, if any.
    pub fn poll(&mut self) {
        let mut newest = None;
        loop {
            match self.sub.try_recv() {
                Ok(None) => break,
                Ok(Some(chunk)) => match self.chunks.push(chunk) {
                    Ok(Some(model)) => newest = Some(model),
                    Ok(None) => {}
                    Err(e) => log::warn!("{}: {e}; waiting for the next version", self.sub.topic()),
                },
                Err(e) => log::warn!("{e}"),
            }
        }
        let Some(model) = newest else {
            return;
        };
        let mut part = self.path.clone().into_os_string();
        part.push(".receiving");
        let part = PathBuf::from(part);
        let written =
            std::fs::write(&part, &model.bytes).and_then(|()| std::fs::rename(&part, &self.path));
        match written {
            Ok(()) => log::info!(
                "model version {} from {} ({} bytes, SHA-256 {}) written to {}",
                model.version,
                self.sub.topic(),
                model.bytes.len(),
                model.sha256,
                self.path.display()
            ),
            Err(e) => log::error!(
                "model version {} from {}: cannot write {}: {e}; the running model goes on",
                model.version,
                self.sub.topic(),
                self.path.display()
            ),
        }
    }
}
