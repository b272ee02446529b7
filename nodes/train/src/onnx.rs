//! ONNX export of a trained actor-critic, per the policy node's model contract
//! (docs/policy_contract.md): a small writer on the ONNX protobuf types tract exposes
//! (`tract_onnx::pb`), opset 17, float32, batch 1, and the contract's metadata.
//!
//! The obstacle network's seven layers are written as three Gemms
//! ([`obstacle_layout`]): the two encoders as one block-diagonal Gemm on the concatenated
//! inputs, the policy and value hidden layers side by side, and the two heads as one
//! block-diagonal Gemm whose output is sliced into `action_mean` and `value`. The
//! function is the same; a runtime pays its per-operator cost 3 times instead of 7
//! (tract: about half the decision latency at these sizes).

use crate::lstm_net::{LstmNet, SensorEncoder};
use crate::net::{MlpSizes, ObstacleNet};
use auv_policy::contract::{ActionMeta, CONTRACT_VERSION, EncoderMeta, NormalizationMeta};
use burn::module::Param;
use burn::nn::Linear;
use burn::nn::conv::Conv2d;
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

    fn int64s(&mut self, name: &str, data: Vec<i64>) -> String {
        self.initializers.push(pb::TensorProto {
            name: name.into(),
            dims: vec![data.len() as i64],
            data_type: pb::tensor_proto::DataType::Int64 as i32,
            int64_data: data,
            ..Default::default()
        });
        name.into()
    }

    /// y = x W + b, W [rows, cols] holding the `layers` (burn's [input, output]
    /// weights) at their places in `gemm` and zero elsewhere, as Gemm's B; b their
    /// biases at their column offsets.
    fn gemm(&mut self, x: &str, gemm: &FusedGemm, layers: [&Linear; 2]) -> String {
        let cols = gemm.cols;
        let (mut w, mut b) = (vec![0.0; gemm.rows * cols], vec![0.0; cols]);
        for (&(r0, c0, [i, o]), layer) in gemm.blocks.iter().zip(layers) {
            assert_eq!(layer.weight.dims(), [i, o], "{} layout", gemm.name);
            let weight = values(layer.weight.val().reshape([i * o]));
            for r in 0..i {
                w[(r0 + r) * cols + c0..][..o].copy_from_slice(&weight[r * o..][..o]);
            }
            if let Some(bias) = &layer.bias {
                b[c0..][..o].copy_from_slice(&values(bias.val()));
            }
        }
        let name = gemm.name;
        let w = self.constant(&format!("{name}.weight"), &[gemm.rows, cols], w);
        let b = self.constant(&format!("{name}.bias"), &[cols], b);
        self.node("Gemm", &[x, &w, &b], &format!("{name}.out"), vec![])
    }

    /// Columns `start..end` of a [1, n] tensor.
    fn slice(&mut self, x: &str, start: usize, end: usize, out: &str) -> String {
        let starts = self.int64s(&format!("{out}.starts"), vec![start as i64]);
        let ends = self.int64s(&format!("{out}.ends"), vec![end as i64]);
        let axes = self.int64s(&format!("{out}.axes"), vec![1]);
        self.node("Slice", &[x, &starts, &ends, &axes], out, vec![])
    }

    /// y = x W + b of one burn Linear (its [input, output] weight is Gemm's B).
    fn linear(&mut self, x: &str, name: &str, layer: &Linear) -> String {
        let [i, o] = layer.weight.dims();
        let w = self.constant(
            &format!("{name}.weight"),
            &[i, o],
            values(layer.weight.val().reshape([i * o])),
        );
        let mut inputs = vec![x.to_owned(), w];
        if let Some(bias) = &layer.bias {
            inputs.push(self.constant(&format!("{name}.bias"), &[o], values(bias.val())));
        }
        let inputs: Vec<&str> = inputs.iter().map(String::as_str).collect();
        self.node("Gemm", &inputs, &format!("{name}.out"), vec![])
    }

    /// A valid-padding convolution with burn's [out, in, k, k] weight (ONNX's).
    fn conv(&mut self, x: &str, name: &str, conv: &Conv2d) -> String {
        let dims = conv.weight.dims();
        let w = self.constant(
            &format!("{name}.weight"),
            &dims,
            values(conv.weight.val().reshape([dims.iter().product::<usize>()])),
        );
        let b = self.constant(
            &format!("{name}.bias"),
            &[dims[0]],
            values(conv.bias.as_ref().expect("conv bias").val()),
        );
        let ints = |name: &str, v: [usize; 2]| pb::AttributeProto {
            name: name.into(),
            r#type: pb::attribute_proto::AttributeType::Ints as i32,
            ints: v.iter().map(|&x| x as i64).collect(),
            ..Default::default()
        };
        self.node(
            "Conv",
            &[x, &w, &b],
            &format!("{name}.out"),
            vec![
                ints("kernel_shape", conv.kernel_size),
                ints("strides", conv.stride),
            ],
        )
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

/// What the model's metadata says besides its weights; the encoder names the task.
pub struct ModelInfo<'a> {
    pub version: &'a str,
    pub encoder: EncoderMeta,
    pub normalization: &'a NormalizationMeta,
    pub action: &'a ActionMeta,
}

impl ModelInfo<'_> {
    /// The contract's metadata entries besides its version.
    fn metadata(&self) -> [(&'static str, String); 5] {
        let (task, encoder) = match &self.encoder {
            EncoderMeta::Obstacle(e) => ("obstacle", json(e)),
            EncoderMeta::Pipeline(e) => ("pipeline", json(e)),
        };
        [
            ("auv.task", task.to_owned()),
            ("auv.model_version", self.version.to_owned()),
            ("auv.encoder", encoder),
            ("auv.normalization", json(self.normalization)),
            ("auv.action", json(self.action)),
        ]
    }
}

fn json(v: &impl serde::Serialize) -> String {
    serde_json::to_string(v).expect("metadata serialises")
}

/// One of the obstacle model's fused Gemms: its initialiser prefix, weight shape
/// [rows, cols], and where its two layers' [input, output] weights sit in it (row and
/// column offset).
pub struct FusedGemm {
    pub name: &'static str,
    pub rows: usize,
    pub cols: usize,
    pub blocks: [(usize, usize, [usize; 2]); 2],
}

/// The obstacle model's three Gemms in graph order, for a network of `sizes`: weight
/// shapes [S + M, 2H], [2H, 2H], [2H, A + 1]; their layers are [`obstacle_layers`]
/// in that order. Shared with [`crate::import`], which reads the layers back out.
pub fn obstacle_layout(sizes: MlpSizes) -> [FusedGemm; 3] {
    let MlpSizes {
        sensor: s,
        motion: m,
        hidden: h,
        actions: a,
    } = sizes;
    [
        FusedGemm {
            name: "encoders",
            rows: s + m,
            cols: 2 * h,
            blocks: [(0, 0, [s, h]), (s, h, [m, h])],
        },
        FusedGemm {
            name: "hidden",
            rows: 2 * h,
            cols: 2 * h,
            blocks: [(0, 0, [2 * h, h]), (0, h, [2 * h, h])],
        },
        FusedGemm {
            name: "heads",
            rows: 2 * h,
            cols: a + 1,
            blocks: [(0, 0, [h, a]), (h, a, [h, 1])],
        },
    ]
}

/// The network's layers in the order [`obstacle_layout`] places them.
pub fn obstacle_layers(net: &ObstacleNet) -> [&Linear; 6] {
    [
        &net.sensor_encoder,
        &net.motion_encoder,
        &net.policy_hidden,
        &net.value_hidden,
        &net.policy_mean,
        &net.value_out,
    ]
}

/// The ONNX model of an obstacle network.
pub fn obstacle_model(net: &ObstacleNet, info: &ModelInfo) -> pb::ModelProto {
    let sizes = net.sizes();
    let mut g = Graph::default();
    let mut x = g.node(
        "Concat",
        &["sensor", "motion"],
        "inputs",
        vec![int_attr("axis", 1)],
    );
    let layout = obstacle_layout(sizes);
    let layers = obstacle_layers(net);
    for (k, (gemm, pair)) in layout.iter().zip(layers.chunks(2)).enumerate() {
        x = g.gemm(&x, gemm, [pair[0], pair[1]]);
        // Tanh after every Gemm but the heads.
        if k + 1 < layout.len() {
            x = g.tanh(&x);
        }
    }
    let a = sizes.actions;
    g.slice(&x, 0, a, "action_mean");
    g.slice(&x, a, a + 1, "value");
    g.log_std(&net.log_std);
    finish(
        g,
        "obstacle_mlp",
        &[
            ("sensor", vec![1, sizes.sensor]),
            ("motion", vec![1, sizes.motion]),
        ],
        &[
            ("action_mean", vec![1, a]),
            ("action_log_std", vec![1, a]),
            ("value", vec![1, 1]),
        ],
        info.metadata(),
    )
}

/// The model proto of a finished graph: its inputs and outputs (float32, these
/// shapes), the contract version and `metadata`.
fn finish(
    g: Graph,
    name: &str,
    inputs: &[(&str, Vec<usize>)],
    outputs: &[(&str, Vec<usize>)],
    metadata: [(&str, String); 5],
) -> pb::ModelProto {
    let info = |v: &[(&str, Vec<usize>)]| v.iter().map(|(n, d)| tensor_info(n, d)).collect();
    pb::ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "auv_train".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        graph: Some(pb::GraphProto {
            name: name.into(),
            node: g.nodes,
            initializer: g.initializers,
            input: info(inputs),
            output: info(outputs),
            ..Default::default()
        }),
        metadata_props: std::iter::once(("auv.contract", CONTRACT_VERSION.to_owned()))
            .chain(metadata)
            .map(|(key, value)| pb::StringStringEntryProto {
                key: key.into(),
                value,
            })
            .collect(),
        ..Default::default()
    }
}

/// A [rows, cols] matrix transposed, row-major.
pub(crate) fn transposed(m: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0.0; m.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = m[r * cols + c];
        }
    }
    t
}

/// The ONNX model of a recurrent network (paper Fig. 7): the sensor encoder
/// (Conv/Relu x 3, Flatten and Gemm/Relu for a frame; Gemm/Relu for a vector), one
/// LSTM step from `h_in`/`c_in` (its gates already in ONNX's i, o, f, c order), the
/// motion encoder, Concat and the shared layer, then the heads.
pub fn lstm_model(net: &LstmNet, info: &ModelInfo) -> pb::ModelProto {
    let sizes = net.sizes();
    let (l, f) = (sizes.lstm, sizes.features());
    let mut g = Graph::default();
    let (fc, sensor_shape, name) = match &net.sensor_encoder {
        SensorEncoder::Cnn(cnn) => {
            let mut x = "sensor".to_owned();
            for (k, conv) in cnn.convs().into_iter().enumerate() {
                x = g.conv(&x, &format!("conv{}", k + 1), conv);
                x = g.node("Relu", &[&x], &format!("{x}.relu"), vec![]);
            }
            let flat = g.node("Flatten", &[&x], "cnn.flat", vec![int_attr("axis", 1)]);
            (
                g.linear(&flat, "cnn_fc", &cnn.fc),
                vec![1, 1, cnn.height, cnn.width],
                "pipeline_cnn_lstm",
            )
        }
        SensorEncoder::Mlp(layer) => (
            g.linear("sensor", "sensor_encoder", layer),
            vec![1, sizes.sensor.row_len()],
            "obstacle_mlp_lstm",
        ),
    };
    let features = g.node("Relu", &[&fc], "features", vec![]);
    let shape = g.int64s("lstm.in_shape", vec![1, 1, f as i64]);
    let seq = g.node("Reshape", &[&features, &shape], "lstm.x", vec![]);
    let w = transposed(
        &values(net.lstm_input.weight.val().reshape([f * 4 * l])),
        f,
        4 * l,
    );
    let r = transposed(
        &values(net.lstm_hidden.weight.val().reshape([l * 4 * l])),
        l,
        4 * l,
    );
    let bias = |layer: &Linear| values(layer.bias.as_ref().expect("LSTM biases").val());
    let w = g.constant("lstm.W", &[1, 4 * l, f], w);
    let r = g.constant("lstm.R", &[1, 4 * l, l], r);
    let b = g.constant(
        "lstm.B",
        &[1, 8 * l],
        [bias(&net.lstm_input), bias(&net.lstm_hidden)].concat(),
    );
    g.nodes.push(pb::NodeProto {
        name: "lstm".into(),
        op_type: "LSTM".into(),
        input: [seq.as_str(), &w, &r, &b, "", "h_in", "c_in"]
            .map(String::from)
            .to_vec(),
        output: ["", "h_out", "c_out"].map(String::from).to_vec(),
        attribute: vec![int_attr("hidden_size", l as i64)],
        ..Default::default()
    });
    let shape = g.int64s("lstm.out_shape", vec![1, l as i64]);
    let memory = g.node("Reshape", &["h_out", &shape], "lstm.feature", vec![]);
    let m = g.linear("motion", "motion_encoder", &net.motion_encoder);
    let m = g.tanh(&m);
    let cat = g.node(
        "Concat",
        &[&features, &memory, &m],
        "shared.in",
        vec![int_attr("axis", 1)],
    );
    let shared = g.linear(&cat, "shared", &net.shared);
    let shared = g.node("Relu", &[&shared], "shared.relu", vec![]);
    let mean = g.linear(&shared, "policy_mean", &net.policy_mean);
    g.node("Identity", &[&mean], "action_mean", vec![]);
    let value = g.linear(&shared, "value_out", &net.value_out);
    g.node("Identity", &[&value], "value", vec![]);
    g.log_std(&net.log_std);
    let a = sizes.actions;
    finish(
        g,
        name,
        &[
            ("sensor", sensor_shape),
            ("motion", vec![1, sizes.motion]),
            ("h_in", vec![1, 1, l]),
            ("c_in", vec![1, 1, l]),
        ],
        &[
            ("action_mean", vec![1, a]),
            ("action_log_std", vec![1, a]),
            ("value", vec![1, 1]),
            ("h_out", vec![1, 1, l]),
            ("c_out", vec![1, 1, l]),
        ],
        info.metadata(),
    )
}

/// The model's file bytes.
pub fn to_bytes(model: &pb::ModelProto) -> Vec<u8> {
    model.encode_to_vec()
}
