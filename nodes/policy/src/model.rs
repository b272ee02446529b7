//! A loaded policy: the contract-checked ONNX model as tract's optimised plan, built
//! once at load, with one reusable execution state, so a decision allocates nothing
//! in the model's graph.

use crate::contract::{self, ContractError, ModelMeta};
use std::path::Path;
use thiserror::Error;
use tract_onnx::prelude::*;

/// Why a model could not be loaded.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not an ONNX model: {reason}")]
    Decode { path: String, reason: String },
    #[error("{path}: does not follow the model contract: {source}")]
    Contract { path: String, source: ContractError },
    #[error("{path}: tract cannot build the model: {reason}")]
    Build { path: String, reason: String },
    #[error("model run failed: {0}")]
    Run(String),
}

/// What the model computed for one observation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outputs {
    pub action_mean: Vec<f32>,
    pub action_log_std: Vec<f32>,
    pub value: f32,
}

/// LSTM state carried from step to step (empty for feed-forward models).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recurrent {
    pub h: Vec<f32>,
    pub c: Vec<f32>,
}

impl Recurrent {
    /// The zero state of a model (the start of an episode).
    pub fn zeros(meta: &ModelMeta) -> Recurrent {
        Recurrent {
            h: vec![0.0; meta.hidden],
            c: vec![0.0; meta.hidden],
        }
    }
}

/// A loaded, checked, optimised policy model.
pub struct Model {
    meta: ModelMeta,
    id: String,
    state: TypedSimpleState,
    shapes: Vec<Vec<usize>>,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("id", &self.id)
            .field("meta", &self.meta)
            .finish()
    }
}

impl Model {
    /// Reads, checks and optimises the model at `path`. The file is read into memory
    /// first (not mapped), so a file rewritten while loading cannot fault the process.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ModelError::Read {
            path: name.clone(),
            source,
        })?;
        Self::from_bytes(&bytes, &name)
    }

    /// As [`Model::load`], from the bytes of a file called `name`.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Model, ModelError> {
        let onnx = tract_onnx::onnx();
        let proto = onnx
            .proto_model_for_read(&mut &bytes[..])
            .map_err(|e| ModelError::Decode {
                path: name.to_owned(),
                reason: format!("{e:#}"),
            })?;
        let meta = contract::check(&proto).map_err(|source| ModelError::Contract {
            path: name.to_owned(),
            source,
        })?;
        let build = |e: TractError| ModelError::Build {
            path: name.to_owned(),
            reason: format!("{e:#}"),
        };
        let mut model = onnx.model_for_proto_model(&proto).map_err(build)?;
        let shapes: Vec<Vec<usize>> = meta.inputs().into_iter().map(|(_, s)| s).collect();
        for (i, shape) in shapes.iter().enumerate() {
            model = model
                .with_input_fact(i, f32::fact(shape.clone()).into())
                .map_err(build)?;
        }
        let plan = model
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(build)?;
        let state = TypedSimpleState::new(&plan).map_err(build)?;
        let file = Path::new(name)
            .file_name()
            .map_or(name.to_owned(), |f| f.to_string_lossy().into_owned());
        let id = if meta.version.is_empty() {
            file
        } else {
            format!("{file}@{}", meta.version)
        };
        Ok(Model {
            meta,
            id,
            state,
            shapes,
        })
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// File name and model version, as policy/step reports it.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Runs the model on a normalised sensor and motion vector; `recurrent` is read
    /// and replaced by the new state (recurrent models).
    pub fn run(
        &mut self,
        sensor: &[f32],
        motion: &[f32],
        recurrent: &mut Recurrent,
    ) -> Result<Outputs, ModelError> {
        let tensor = |data: &[f32], shape: &[usize]| -> Result<TValue, ModelError> {
            Tensor::from_shape(shape, data)
                .map(|t| t.into_tvalue())
                .map_err(|e| ModelError::Run(format!("{e:#}")))
        };
        let mut inputs: TVec<TValue> = tvec![
            tensor(sensor, &self.shapes[0])?,
            tensor(motion, &self.shapes[1])?,
        ];
        if self.meta.hidden > 0 {
            inputs.push(tensor(&recurrent.h, &self.shapes[2])?);
            inputs.push(tensor(&recurrent.c, &self.shapes[3])?);
        }
        let out = self
            .state
            .run(inputs)
            .map_err(|e| ModelError::Run(format!("{e:#}")))?;
        let flat = |i: usize| -> Result<Vec<f32>, ModelError> {
            out[i]
                .try_as_plain_ram()
                .and_then(|v| v.as_slice::<f32>().map(<[f32]>::to_vec))
                .map_err(|e| ModelError::Run(format!("{e:#}")))
        };
        if self.meta.hidden > 0 {
            recurrent.h = flat(3)?;
            recurrent.c = flat(4)?;
        }
        Ok(Outputs {
            action_mean: flat(0)?,
            action_log_std: flat(1)?,
            value: flat(2)?.first().copied().unwrap_or(f32::NAN),
        })
    }
}
