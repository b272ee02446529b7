//! ONNX export of a trained actor-critic, per the policy node's model contract
//! (docs/policy_contract.md): a small writer on the ONNX protobuf types tract exposes
//! (`tract_onnx::pb`), opset 17, float32, batch 1, and the contract's metadata.

use crate::net::ObstacleNet;
use auv_policy::contract::{ActionMeta, CONTRACT_VERSION, NormalizationMeta, ObstacleEncoderMeta};
use burn::module::Param;
use burn::nn::Linear;
use burn::prelude::*;
use prost::Message;
use tract_onnx::pb;

const OPSET: i64 = 17;
/// The IR version that goes with opset 17.
const IR_VERSION: i64 = 8;

/// Collects one graph's nodes and initialisers.
#[derive(Default)]
struct Graph {
    nodes: Vec<pb::NodeProto>,
    initializers: Vec<pb::TensorProto>,
}

fn values(t: Tensor<1>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_to_vec::<f32>()
        .expect("float32 tensor")
}

fn int_attr(name: &str, v: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i: v,
        ..Default::default()
    }
}

impl Graph {
    fn constant(&mut self, name: &str, dims: &[usize], data: Vec<f32>) -> String {
        assert_eq!(dims.iter().product::<usize>(), data.len(), "{name}");
        self.initializers.push(pb::TensorProto {
            name: name.into(),
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: pb::tensor_proto::DataType::Float as i32,
            float_data: data,
            ..Default::default()
        });
        name.into()
    }

    fn node(
        &mut self,
        op: &str,
        inputs: &[&str],
        output: &str,
        attributes: Vec<pb::AttributeProto>,
    ) -> String {
        self.nodes.push(pb::NodeProto {
            name: output.into(),
            op_type: op.into(),
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![output.into()],
            attribute: attributes,
            ..Default::default()
        });
        output.into()
    }

    /// y = x W + b, burn's [input, output] weight as Gemm's B (no transpose).
    fn gemm(&mut self, x: &str, name: &str, layer: &Linear, out: Option<&str>) -> String {
        let [i, o] = layer.weight.dims();
        let w = layer.weight.val().reshape([i * o]);
        let w = self.constant(&format!("{name}.weight"), &[i, o], values(w));
        let b = match &layer.bias {
            Some(b) => values(b.val()),
            None => vec![0.0; o],
        };
        let b = self.constant(&format!("{name}.bias"), &[o], b);
        let y = out.map_or_else(|| format!("{name}.out"), str::to_owned);
        self.node("Gemm", &[x, &w, &b], &y, vec![])
    }

    fn tanh(&mut self, x: &str) -> String {
        self.node("Tanh", &[x], &format!("{x}.tanh"), vec![])
    }

    /// The state-independent log-std as a constant [1, A] output.
    fn log_std(&mut self, log_std: &Param<Tensor<1>>) -> String {
        let v = values(log_std.val());
        let c = self.constant("log_std", &[1, v.len()], v);
        self.node("Identity", &[&c], "action_log_std", vec![])
    }
}

fn tensor_info(name: &str, dims: &[usize]) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{Dimension, dimension::Value};
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto {
                    dim: dims
                        .iter()
                        .map(|&d| Dimension {
                            value: Some(Value::DimValue(d as i64)),
                            ..Default::default()
                        })
                        .collect(),
                }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// What the model's metadata says besides its weights.
pub struct ObstacleModelInfo<'a> {
    pub version: &'a str,
    pub encoder: &'a ObstacleEncoderMeta,
    pub normalization: &'a NormalizationMeta,
    pub action: &'a ActionMeta,
}

fn json(v: &impl serde::Serialize) -> String {
    serde_json::to_string(v).expect("metadata serialises")
}

/// The ONNX model of an obstacle network.
pub fn obstacle_model(net: &ObstacleNet, info: &ObstacleModelInfo) -> pb::ModelProto {
    let sizes = net.sizes();
    let mut g = Graph::default();
    let s = g.gemm("sensor", "sensor_encoder", &net.sensor_encoder, None);
    let s = g.tanh(&s);
    let m = g.gemm("motion", "motion_encoder", &net.motion_encoder, None);
    let m = g.tanh(&m);
    let shared = g.node("Concat", &[&s, &m], "shared", vec![int_attr("axis", 1)]);
    let p = g.gemm(&shared, "policy_hidden", &net.policy_hidden, None);
    let p = g.tanh(&p);
    g.gemm(&p, "policy_mean", &net.policy_mean, Some("action_mean"));
    g.log_std(&net.log_std);
    let v = g.gemm(&shared, "value_hidden", &net.value_hidden, None);
    let v = g.tanh(&v);
    g.gemm(&v, "value_out", &net.value_out, Some("value"));
    let metadata = [
        ("auv.contract", CONTRACT_VERSION.to_owned()),
        ("auv.task", "obstacle".to_owned()),
        ("auv.model_version", info.version.to_owned()),
        ("auv.encoder", json(info.encoder)),
        ("auv.normalization", json(info.normalization)),
        ("auv.action", json(info.action)),
    ];
    let a = sizes.actions;
    pb::ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "auv_train".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        graph: Some(pb::GraphProto {
            name: "obstacle_mlp".into(),
            node: g.nodes,
            initializer: g.initializers,
            input: vec![
                tensor_info("sensor", &[1, sizes.sensor]),
                tensor_info("motion", &[1, sizes.motion]),
            ],
            output: vec![
                tensor_info("action_mean", &[1, a]),
                tensor_info("action_log_std", &[1, a]),
                tensor_info("value", &[1, 1]),
            ],
            ..Default::default()
        }),
        metadata_props: metadata
            .into_iter()
            .map(|(key, value)| pb::StringStringEntryProto {
                key: key.into(),
                value,
            })
            .collect(),
        ..Default::default()
    }
}

/// The model's file bytes.
pub fn to_bytes(model: &pb::ModelProto) -> Vec<u8> {
    model.encode_to_vec()
}
