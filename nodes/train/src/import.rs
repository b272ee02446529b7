//! The inverse of [`crate::onnx`]: a model file back into a trainable network, so a
//! deployed policy (or one recorded in a bag) is where training starts. Only files of
//! our writer's layout are read: the initialisers are looked up by the names it gives
//! them, after the contract check. A feed-forward obstacle network's layers are read
//! out of the blocks of the fused Gemms the writer put them in (the rest of each Gemm
//! must be zero); a recurrent network's each have their own initialiser.

use crate::lstm_net::{LstmNet, LstmSizes, SensorEncoder, SensorShape};
use crate::net::{MlpSizes, ObstacleNet};
use crate::onnx::{FusedGemm, obstacle_layout, transposed};
use auv_policy::contract::{self, ContractError, EncoderMeta, ModelMeta, Task};
use burn::module::Param;
use burn::nn::Linear;
use burn::nn::conv::Conv2d;
use burn::prelude::*;
use prost::Message;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tract_onnx::pb;

/// A model file that cannot be trained from.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("{path}: not an ONNX model: {reason}")]
    Decode { path: PathBuf, reason: String },
    #[error("{path}: {source}")]
    Contract {
        path: PathBuf,
        source: ContractError,
    },
    #[error("{path}: a {task} model where a feed-forward obstacle model is needed")]
    Task { path: PathBuf, task: &'static str },
    #[error(
        "{path}: a recurrent obstacle model (inputs h_in, c_in); bags and a feed-forward \
         network (network.recurrent false) need a feed-forward one"
    )]
    Recurrent { path: PathBuf },
    #[error(
        "{path}: a feed-forward obstacle model; a recurrent network (network.recurrent) \
         trains from a recurrent one (inputs h_in, c_in)"
    )]
    FeedForward { path: PathBuf },
    #[error("{path}: initialiser {name}: {reason} (expected the layout auv_train writes)")]
    Layout {
        path: PathBuf,
        name: String,
        reason: String,
    },
}

/// A model file, decoded and its contract checked.
fn read(path: &Path) -> Result<(pb::ModelProto, ModelMeta), ImportError> {
    let bytes = std::fs::read(path).map_err(|error| ImportError::Io {
        path: path.to_owned(),
        error,
    })?;
    let proto = pb::ModelProto::decode(&bytes[..]).map_err(|e| ImportError::Decode {
        path: path.to_owned(),
        reason: e.to_string(),
    })?;
    let meta = contract::check(&proto).map_err(|source| ImportError::Contract {
        path: path.to_owned(),
        source,
    })?;
    Ok((proto, meta))
}

/// The network and contract of a feed-forward obstacle model written by
/// [`crate::onnx::obstacle_model`].
pub fn obstacle_net(path: &Path, device: &Device) -> Result<(ObstacleNet, ModelMeta), ImportError> {
    let (proto, meta) = read(path)?;
    let EncoderMeta::Obstacle(_) = &meta.encoder else {
        return Err(ImportError::Task {
            path: path.to_owned(),
            task: Task::Pipeline.name(),
        });
    };
    if meta.recurrent() {
        return Err(ImportError::Recurrent {
            path: path.to_owned(),
        });
    }
    let tensors = Tensors::of(path, &proto, device);
    let sizes = MlpSizes {
        sensor: meta.sensor_len(),
        motion: meta.motion_len(),
        hidden: tensors
            .dims("encoders.weight")?
            .get(1)
            .map_or(0, |cols| cols / 2),
        actions: meta.actions(),
    };
    // In obstacle_layers' order.
    let mut layers = Vec::new();
    for gemm in obstacle_layout(sizes) {
        layers.extend(tensors.blocks(&gemm)?);
    }
    let [
        sensor_encoder,
        motion_encoder,
        policy_hidden,
        value_hidden,
        policy_mean,
        value_out,
    ] = <[Linear; 6]>::try_from(layers).expect("two layers in each of the three Gemms");
    let net = ObstacleNet {
        sensor_encoder,
        motion_encoder,
        policy_hidden,
        policy_mean,
        value_hidden,
        value_out,
        log_std: Param::from_tensor(
            tensors
                .get("log_std", &[1, sizes.actions])?
                .reshape([sizes.actions]),
        ),
    };
    Ok((net, meta))
}

/// The network and contract of a recurrent model (either task) written by
/// [`crate::onnx::lstm_model`]; its sizes are the file's (compare
/// [`LstmNet::sizes`] with the config's).
pub fn lstm_net(path: &Path, device: &Device) -> Result<(LstmNet, ModelMeta), ImportError> {
    let (proto, meta) = read(path)?;
    if !meta.recurrent() {
        return Err(ImportError::FeedForward {
            path: path.to_owned(),
        });
    }
    let tensors = Tensors::of(path, &proto, device);
    let sensor = match &meta.encoder {
        EncoderMeta::Pipeline(e) => SensorShape::Frame {
            width: e.width,
            height: e.height,
        },
        EncoderMeta::Obstacle(_) => SensorShape::Vector(meta.sensor_len()),
    };
    let lstm_r = tensors.dims("lstm.R")?;
    let sizes = LstmSizes {
        sensor,
        motion: meta.motion_len(),
        lstm: lstm_r.get(2).copied().unwrap_or(0),
        hidden: tensors
            .dims("motion_encoder.weight")?
            .get(1)
            .copied()
            .unwrap_or(0),
        actions: meta.actions(),
    };
    if sizes.lstm == 0 || sizes.hidden == 0 {
        return Err(tensors.error("lstm.R", format!("shape {lstm_r:?}, expected [1, 4 h, h]")));
    }
    // A network of the file's sizes, every parameter then read over its own.
    let mut net = LstmNet::new(sizes, 0.0, 0, device);
    match &mut net.sensor_encoder {
        SensorEncoder::Cnn(cnn) => {
            for (k, conv) in [&mut cnn.conv1, &mut cnn.conv2, &mut cnn.conv3]
                .into_iter()
                .enumerate()
            {
                tensors.read_conv(&format!("conv{}", k + 1), conv)?;
            }
            tensors.read_linear("cnn_fc", &mut cnn.fc)?;
        }
        SensorEncoder::Mlp(layer) => tensors.read_linear("sensor_encoder", layer)?,
    }
    let (l, f) = (sizes.lstm, sizes.features());
    // ONNX's W [1, 4 l, f] and R [1, 4 l, l] are the layers' [input, output] weights
    // transposed; B [1, 8 l] is W's bias, then R's.
    let w = tensors.floats("lstm.W", &[1, 4 * l, f])?;
    let r = tensors.floats("lstm.R", &[1, 4 * l, l])?;
    let b = tensors.floats("lstm.B", &[1, 8 * l])?;
    let layer = |w: Vec<f32>, bias: &[f32], input: usize| Linear {
        weight: Param::from_tensor(Tensor::from_data(
            TensorData::new(transposed(&w, 4 * l, input), [input, 4 * l]),
            device,
        )),
        bias: Some(Param::from_tensor(Tensor::from_data(
            TensorData::new(bias.to_vec(), [4 * l]),
            device,
        ))),
    };
    net.lstm_input = layer(w, &b[..4 * l], f);
    net.lstm_hidden = layer(r, &b[4 * l..], l);
    tensors.read_linear("motion_encoder", &mut net.motion_encoder)?;
    tensors.read_linear("shared", &mut net.shared)?;
    tensors.read_linear("policy_mean", &mut net.policy_mean)?;
    tensors.read_linear("value_out", &mut net.value_out)?;
    net.log_std = Param::from_tensor(
        tensors
            .get("log_std", &[1, sizes.actions])?
            .reshape([sizes.actions]),
    );
    Ok((net, meta))
}

struct Tensors<'a> {
    path: &'a Path,
    initializers: BTreeMap<&'a str, &'a pb::TensorProto>,
    device: &'a Device,
}

impl<'a> Tensors<'a> {
    fn of(path: &'a Path, proto: &'a pb::ModelProto, device: &'a Device) -> Tensors<'a> {
        let initializers = proto
            .graph
            .iter()
            .flat_map(|g| &g.initializer)
            .map(|t| (t.name.as_str(), t))
            .collect();
        Tensors {
            path,
            initializers,
            device,
        }
    }

    /// `layer`'s weight and bias from `name`.weight and `name`.bias, which must have
    /// its shapes (burn's [input, output] weight is the writer's Gemm B).
    fn read_linear(&self, name: &str, layer: &mut Linear) -> Result<(), ImportError> {
        layer.weight =
            Param::from_tensor(self.get(&format!("{name}.weight"), &layer.weight.dims())?);
        let [_, o] = layer.weight.dims();
        layer.bias = Some(Param::from_tensor(self.get(&format!("{name}.bias"), &[o])?));
        Ok(())
    }

    /// `conv`'s [out, in, k, k] weight and bias, as [`Tensors::read_linear`].
    fn read_conv(&self, name: &str, conv: &mut Conv2d) -> Result<(), ImportError> {
        conv.weight = Param::from_tensor(self.get(&format!("{name}.weight"), &conv.weight.dims())?);
        let out = conv.weight.dims()[0];
        conv.bias = Some(Param::from_tensor(
            self.get(&format!("{name}.bias"), &[out])?,
        ));
        Ok(())
    }

    fn error(&self, name: &str, reason: String) -> ImportError {
        ImportError::Layout {
            path: self.path.to_owned(),
            name: name.to_owned(),
            reason,
        }
    }

    fn find(&self, name: &str) -> Result<&pb::TensorProto, ImportError> {
        self.initializers
            .get(name)
            .copied()
            .ok_or_else(|| self.error(name, "missing".into()))
    }

    fn dims(&self, name: &str) -> Result<Vec<usize>, ImportError> {
        Ok(self.find(name)?.dims.iter().map(|&d| d as usize).collect())
    }

    /// The float32 initialiser `name`, which must have shape `dims`.
    fn get<const D: usize>(&self, name: &str, dims: &[usize; D]) -> Result<Tensor<D>, ImportError> {
        let data = self.floats(name, dims)?;
        Ok(Tensor::from_data(TensorData::new(data, *dims), self.device))
    }

    fn floats(&self, name: &str, dims: &[usize]) -> Result<Vec<f32>, ImportError> {
        let t = self.find(name)?;
        let found = self.dims(name)?;
        if found != dims {
            return Err(self.error(name, format!("shape {found:?}, expected {dims:?}")));
        }
        if t.data_type != pb::tensor_proto::DataType::Float as i32 {
            return Err(self.error(name, format!("data type {}, expected float", t.data_type)));
        }
        let n: usize = dims.iter().product();
        let data: Vec<f32> = if !t.float_data.is_empty() {
            t.float_data.clone()
        } else {
            t.raw_data
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect()
        };
        if data.len() != n {
            return Err(self.error(name, format!("{} values for shape {dims:?}", data.len())));
        }
        if let Some(bad) = data.iter().find(|v| !v.is_finite()) {
            return Err(self.error(name, format!("holds {bad}")));
        }
        Ok(data)
    }

    /// The layers of a fused Gemm (B [rows, cols], burn's own [input, output]
    /// layout, and C [cols]), each [input, output] block at its (row, column) offset;
    /// every weight outside the blocks must be zero, or the file is not our layout.
    fn blocks(&self, gemm: &FusedGemm) -> Result<Vec<Linear>, ImportError> {
        let cols = gemm.cols;
        let weight_name = format!("{}.weight", gemm.name);
        let mut w = self.floats(&weight_name, &[gemm.rows, cols])?;
        let b = self.floats(&format!("{}.bias", gemm.name), &[cols])?;
        let mut layers = Vec::new();
        for &(r0, c0, [i, o]) in &gemm.blocks {
            let mut weight = Vec::with_capacity(i * o);
            for r in 0..i {
                let row = &mut w[(r0 + r) * cols + c0..][..o];
                weight.extend_from_slice(row);
                row.fill(0.0);
            }
            layers.push(Linear {
                weight: Param::from_tensor(Tensor::from_data(
                    TensorData::new(weight, [i, o]),
                    self.device,
                )),
                bias: Some(Param::from_tensor(Tensor::from_data(
                    TensorData::new(b[c0..c0 + o].to_vec(), [o]),
                    self.device,
                ))),
            });
        }
        if let Some(k) = w.iter().position(|&v| v != 0.0) {
            let (r, c) = (k / cols, k % cols);
            return Err(self.error(
                &weight_name,
                format!(
                    "weight [{r}, {c}] = {} lies outside every layer's block",
                    w[k]
                ),
            ));
        }
        Ok(layers)
    }
}
