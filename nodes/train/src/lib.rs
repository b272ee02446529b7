//! Training: PPO with shared encoders over online rollouts (the same sim, sensor,
//! reward and encoder crates in-process) and offline bags, with ONNX export.
