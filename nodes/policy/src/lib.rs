//! Policy: observation encoders shared with the trainer, the ONNX model contract and
//! tract inference; the `policy_node` turns observations into thruster setpoints.
