//! ONNX model files, as policy_node loads them on start and on every hot reload:
//! decoded, checked against the model contract, optimised by tract and, when
//! accepted, run for one decision (the step a swapped-in model takes first).

use auv_msgs::image::ImageView;
use auv_policy::contract::EncoderMeta;
use auv_policy::{Mode, Model, Motion, Observation, Runner, Sampler};

/// Accepted: loaded and decided.
pub fn run(data: &[u8]) -> bool {
    let Ok(model) = Model::from_bytes(data, "fuzzed.onnx") else {
        return false;
    };
    let encoder = model.meta().encoder.clone();
    let mut runner = Runner::new(model, Sampler::new(Mode::Deterministic, 0));
    let motion = Motion::default();
    let pixels = [90u8; 2 * 2 * 3];
    let step = match encoder {
        EncoderMeta::Obstacle(e) => runner.step(Observation::Obstacle {
            stamp_ns: 0,
            ranges: &vec![5.0; e.beams],
            motion,
            beacon: None,
        }),
        EncoderMeta::Pipeline(_) => runner.step(Observation::Pipeline {
            image: ImageView::new("rgb8", 2, 2, 6, &pixels).expect("a valid frame"),
            motion,
        }),
    };
    step.is_ok()
}

/// The shipped obstacle models: the paper's, and the beacon model with the planner.
pub fn seeds() -> Vec<Vec<u8>> {
    ["obstacle.onnx", "obstacle_beacon.onnx"]
        .iter()
        .map(|m| {
            let shipped = crate::repo_root().join("nodes/policy/models").join(m);
            std::fs::read(shipped).expect("read a shipped obstacle model")
        })
        .collect()
}
