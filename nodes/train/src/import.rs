//! The inverse of [`crate::onnx`]: an obstacle model file back into a trainable
//! network, so a deployed policy (or one recorded in a bag) is where training starts.
//! Only files of our writer's layout are read: the initialisers are looked up by the
//! names it gives them, after the contract check, and each layer is read out of the
//! block of the fused Gemm the writer put it in (the rest of each Gemm must be zero).

use crate::net::{MlpSizes, ObstacleNet};
use crate::onnx::{FusedGemm, obstacle_layout};
use auv_policy::contract::{self, ContractError, EncoderMeta, ModelMeta, Task};
use burn::module::Param;
use burn::nn::Linear;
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
    #[error("{path}: a {task} model; only obstacle models can be trained from a file yet")]
    Task { path: PathBuf, task: &'static str },
    #[error(
        "{path}: a recurrent obstacle model (inputs h_in, c_in); training from a file or \
         from bags needs a feed-forward one"
    )]
    Recurrent { path: PathBuf },
    #[error(
        "{path}: initialiser {name}: {reason} (expected the layout auv_train writes: \
         encoders, hidden, heads .weight/.bias and log_std)"
    )]
    Layout {
        path: PathBuf,
        name: String,
        reason: String,
    },
}

/// The network and contract of an obstacle model written by [`crate::onnx`].
pub fn obstacle_net(path: &Path, device: &Device) -> Result<(ObstacleNet, ModelMeta), ImportError> {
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
    let initializers: BTreeMap<&str, &pb::TensorProto> = proto
        .graph
        .iter()
        .flat_map(|g| &g.initializer)
        .map(|t| (t.name.as_str(), t))
        .collect();
    let tensors = Tensors {
        path,
        initializers,
        device,
    };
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

struct Tensors<'a> {
    path: &'a Path,
    initializers: BTreeMap<&'a str, &'a pb::TensorProto>,
    device: &'a Device,
}

impl Tensors<'_> {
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
