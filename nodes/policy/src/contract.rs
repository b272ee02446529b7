//! The model contract (docs/policy_contract.md), checked when a model is loaded: the
//! task, the input and output names, shapes and types, and the metadata that tells the
//! node how to encode observations and map actions. A model that does not match is
//! refused with an error that names what was expected and what was found.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use thiserror::Error;
use tract_onnx::pb;

/// The contract version this code implements (`auv.contract`).
pub const CONTRACT_VERSION: &str = "1";

/// Why a model was refused.
#[derive(Debug, Error)]
pub enum ContractError {
    #[error(
        "metadata `{key}` is missing (the contract needs auv.contract, auv.task, auv.encoder, auv.normalization, auv.action)"
    )]
    MissingMetadata { key: &'static str },
    #[error("metadata `{key}` is not valid: {reason}")]
    BadMetadata { key: &'static str, reason: String },
    #[error("contract version {found:?} is not supported (expected {CONTRACT_VERSION:?})")]
    Version { found: String },
    #[error("{kind} names: expected {expected:?}, found {found:?}")]
    Names {
        kind: &'static str,
        expected: Vec<String>,
        found: Vec<String>,
    },
    #[error("graph output `{name}` is not computed by any node, input or initializer")]
    Unwired { name: String },
    #[error("{kind} `{name}`: expected shape {expected:?} float32, found {found}")]
    Shape {
        kind: &'static str,
        name: String,
        expected: Vec<usize>,
        found: String,
    },
}

/// The task a model was trained for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    Obstacle,
    Pipeline,
}

impl Task {
    pub fn name(self) -> &'static str {
        match self {
            Task::Obstacle => "obstacle",
            Task::Pipeline => "pipeline",
        }
    }
}

/// `auv.encoder` of an obstacle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleEncoderMeta {
    /// Sonar beams, in scan order.
    pub beams: usize,
    /// Ranges are divided by this, m.
    pub range_max_m: f64,
    /// Size of the one-hot waypoint code.
    pub waypoints: usize,
    /// The beacon fix in the motion input (the variant for unknown places); absent in
    /// the paper's models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beacon: Option<BeaconEncoderMeta>,
    /// The onboard planner's heading in the motion input (beacon models only; see
    /// [`crate::planner`]); absent in models without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<PlannerMeta>,
}

impl ObstacleEncoderMeta {
    /// Length of the motion vector: u, v, r, cos and sin of the heading, the one-hot
    /// waypoint code, the beacon fix, then the planner's heading.
    pub fn motion_len(&self) -> usize {
        5 + self.waypoints
            + self.beacon.as_ref().map_or(0, |_| BEACON_INPUTS)
            + self.planner.as_ref().map_or(0, |_| PLANNER_INPUTS)
    }
}

/// How a beacon fix (range and bearing to the current waypoint's pinger) is encoded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeaconEncoderMeta {
    /// The range is divided by this, m.
    pub range_max_m: f64,
    /// A fix older than this is not used, s.
    pub max_age_s: f64,
}

/// Motion elements a beacon fix adds: range, cos and sin of the bearing, fix present.
pub const BEACON_INPUTS: usize = 4;

/// What the onboard planner needs to know of the vehicle's sensors: where its sonar's
/// echoes come from, and how far to trust each beacon fix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerMeta {
    /// The sonar's origin in body FLU x-y, m.
    pub sonar_mount_flu_m: [f64; 2],
    /// Each beam's centre ray from the body's forward axis (to port positive), deg,
    /// in scan order.
    pub beam_bearings_deg: Vec<f64>,
    /// A range at or beyond this is no echo, m (with range noise, a beam with nothing
    /// in it reads a little under its maximum).
    pub echo_max_m: f64,
    /// The beacon receiver's Gaussian range and bearing errors, m and deg.
    pub beacon_range_std_m: f64,
    pub beacon_bearing_std_deg: f64,
}

/// Motion elements the planner adds: cos and sin of its heading error, heading present.
pub const PLANNER_INPUTS: usize = 3;

/// `auv.encoder` of a pipeline model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineEncoderMeta {
    /// The frame is resized to this, px.
    pub width: usize,
    pub height: usize,
    /// Red, green, blue weights of the grey frame.
    pub grey_weights: [f64; 3],
    /// The pipe's centre line, found in the full frame by this extraction (reward_node's
    /// `extractor` section, as in training), in the motion input beside the frame
    /// ([`crate::centre_input`]); absent in models that see the frame alone (the
    /// paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_line: Option<auv_reward::ExtractorParams>,
}

impl PipelineEncoderMeta {
    /// Length of the motion vector: u, v, r, cos and sin of the heading, then the
    /// centre line's inputs.
    pub fn motion_len(&self) -> usize {
        5 + self
            .centre_line
            .as_ref()
            .map_or(0, |_| crate::centre_input::CENTRE_LINE_INPUTS)
    }
}

/// How observations are encoded.
#[derive(Debug, Clone, PartialEq)]
pub enum EncoderMeta {
    Obstacle(ObstacleEncoderMeta),
    Pipeline(PipelineEncoderMeta),
}

/// In words, for messages about a model that does not fit (e.g. "5 sonar beams to
/// 10 m, a one-hot code of 3 waypoints").
impl std::fmt::Display for EncoderMeta {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EncoderMeta::Obstacle(e) => {
                write!(f, "{} sonar beams to {} m, ", e.beams, e.range_max_m)?;
                match e.waypoints {
                    0 => write!(f, "no one-hot waypoint code")?,
                    n => write!(f, "a one-hot code of {n} waypoints")?,
                }
                if e.beacon.is_some() {
                    write!(f, ", the beacon fix")?;
                }
                if e.planner.is_some() {
                    write!(f, ", the planner's heading")?;
                }
                Ok(())
            }
            EncoderMeta::Pipeline(e) => {
                write!(
                    f,
                    "a {}x{} grey frame (weights {:?})",
                    e.width, e.height, e.grey_weights
                )?;
                if e.centre_line.is_some() {
                    write!(f, " and the centre line extracted from it")?;
                }
                Ok(())
            }
        }
    }
}

/// In words: the action names and each thruster's row.
impl std::fmt::Display for ActionMeta {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "actions {} on thrusters", self.names.join(", "))?;
        for (k, row) in self.thrusters.iter().enumerate() {
            let row: Vec<String> = row.iter().map(|w| w.to_string()).collect();
            write!(f, "{} [{}]", if k == 0 { "" } else { "," }, row.join(", "))?;
        }
        Ok(())
    }
}

/// Running mean and standard deviation of one input, per element or one value for
/// all elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

/// `auv.normalization`: x' = clip((x - mean) / std, -clip, clip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalizationMeta {
    pub clip: f32,
    pub sensor: Stats,
    pub motion: Stats,
}

/// `auv.action`: setpoint i = clip(sum_j thrusters[i][j] action_j, -1, 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionMeta {
    pub names: Vec<String>,
    pub thrusters: Vec<Vec<f64>>,
}

/// Everything the contract says about a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelMeta {
    pub task: Task,
    pub version: String,
    pub encoder: EncoderMeta,
    pub normalization: NormalizationMeta,
    pub action: ActionMeta,
    /// LSTM state size of a recurrent model (every pipeline model; an obstacle model
    /// with `h_in`), 0 for feed-forward ones.
    pub hidden: usize,
}

/// Thrusters of the Girona 500 the action mapping drives.
pub const THRUSTERS: usize = 5;

impl ModelMeta {
    /// Number of actions.
    pub fn actions(&self) -> usize {
        self.action.names.len()
    }

    /// Whether the model carries an LSTM state from step to step: the pipeline
    /// task's always, an obstacle model's when it has `h_in`.
    pub fn recurrent(&self) -> bool {
        self.task == Task::Pipeline || self.hidden > 0
    }

    /// Input names and shapes the contract requires, in order.
    pub fn inputs(&self) -> Vec<(&'static str, Vec<usize>)> {
        let sensor = match &self.encoder {
            EncoderMeta::Obstacle(e) => vec![1, e.beams],
            EncoderMeta::Pipeline(e) => vec![1, 1, e.height, e.width],
        };
        let mut i = vec![("sensor", sensor), ("motion", vec![1, self.motion_len()])];
        if self.recurrent() {
            i.push(("h_in", vec![1, 1, self.hidden]));
            i.push(("c_in", vec![1, 1, self.hidden]));
        }
        i
    }

    /// Output names and shapes the contract requires, in order.
    pub fn outputs(&self) -> Vec<(&'static str, Vec<usize>)> {
        let a = self.actions();
        let mut o = vec![
            ("action_mean", vec![1, a]),
            ("action_log_std", vec![1, a]),
            ("value", vec![1, 1]),
        ];
        if self.recurrent() {
            o.push(("h_out", vec![1, 1, self.hidden]));
            o.push(("c_out", vec![1, 1, self.hidden]));
        }
        o
    }

    /// Length of the motion vector: u, v, r, cos and sin of the heading, then the
    /// one-hot waypoint code and the beacon fix (obstacle task) or the centre line
    /// (pipeline task).
    pub fn motion_len(&self) -> usize {
        match &self.encoder {
            EncoderMeta::Obstacle(e) => e.motion_len(),
            EncoderMeta::Pipeline(e) => e.motion_len(),
        }
    }

    /// Length of the sensor vector.
    pub fn sensor_len(&self) -> usize {
        match &self.encoder {
            EncoderMeta::Obstacle(e) => e.beams,
            EncoderMeta::Pipeline(e) => e.width * e.height,
        }
    }
}

fn metadata<'a>(
    map: &'a BTreeMap<&str, &str>,
    key: &'static str,
) -> Result<&'a str, ContractError> {
    map.get(key)
        .copied()
        .ok_or(ContractError::MissingMetadata { key })
}

fn json<T: serde::de::DeserializeOwned>(
    map: &BTreeMap<&str, &str>,
    key: &'static str,
) -> Result<T, ContractError> {
    serde_json::from_str(metadata(map, key)?).map_err(|e| ContractError::BadMetadata {
        key,
        reason: e.to_string(),
    })
}

fn bad(key: &'static str, reason: impl Into<String>) -> ContractError {
    ContractError::BadMetadata {
        key,
        reason: reason.into(),
    }
}

/// Shape and element type of a graph input or output, as text for messages, and the
/// shape if it is fully known float32.
fn describe(v: &pb::ValueInfoProto) -> (String, Option<Vec<usize>>) {
    use pb::tensor_shape_proto::dimension::Value as Dim;
    use pb::type_proto::Value;
    let Some(Value::TensorType(t)) = v.r#type.as_ref().and_then(|t| t.value.as_ref()) else {
        return ("not a tensor".into(), None);
    };
    let dims: Vec<String> = t
        .shape
        .as_ref()
        .map(|s| {
            s.dim
                .iter()
                .map(|d| match &d.value {
                    Some(Dim::DimValue(n)) => n.to_string(),
                    Some(Dim::DimParam(p)) => p.clone(),
                    None => "?".into(),
                })
                .collect()
        })
        .unwrap_or_default();
    let float = t.elem_type == pb::tensor_proto::DataType::Float as i32;
    let known: Option<Vec<usize>> = dims.iter().map(|d| d.parse().ok()).collect();
    let text = format!(
        "[{}] {}",
        dims.join(", "),
        pb::tensor_proto::DataType::try_from(t.elem_type)
            .map(|d| d.as_str_name().to_lowercase())
            .unwrap_or_else(|_| format!("type {}", t.elem_type))
    );
    (text, known.filter(|_| float))
}

/// Checks a parsed ONNX model against the contract and returns its metadata.
pub fn check(model: &pb::ModelProto) -> Result<ModelMeta, ContractError> {
    let map: BTreeMap<&str, &str> = model
        .metadata_props
        .iter()
        .map(|e| (e.key.as_str(), e.value.as_str()))
        .collect();
    let version = metadata(&map, "auv.contract")?;
    if version != CONTRACT_VERSION {
        return Err(ContractError::Version {
            found: version.to_owned(),
        });
    }
    let task: Task = serde_json::from_value(serde_json::Value::String(
        metadata(&map, "auv.task")?.to_owned(),
    ))
    .map_err(|_| bad("auv.task", "expected \"obstacle\" or \"pipeline\""))?;
    let encoder = match task {
        Task::Obstacle => {
            let e: ObstacleEncoderMeta = json(&map, "auv.encoder")?;
            if e.beams == 0 || !(e.range_max_m.is_finite() && e.range_max_m > 0.0) {
                return Err(bad("auv.encoder", "beams must be >= 1 and range_max_m > 0"));
            }
            if let Some(b) = &e.beacon {
                let positive = |v: f64| v.is_finite() && v > 0.0;
                if !(positive(b.range_max_m) && positive(b.max_age_s)) {
                    return Err(bad(
                        "auv.encoder",
                        "beacon range_max_m and max_age_s must be > 0",
                    ));
                }
            }
            if let Some(p) = &e.planner {
                check_planner(p, &e)?;
            }
            EncoderMeta::Obstacle(e)
        }
        Task::Pipeline => {
            let e: PipelineEncoderMeta = json(&map, "auv.encoder")?;
            if e.width == 0 || e.height == 0 || e.width * e.height > 4096 * 4096 {
                return Err(bad("auv.encoder", "width and height must be 1..4096"));
            }
            if auv_msgs::image::GreyWeights::new(e.grey_weights).is_err() {
                return Err(bad("auv.encoder", "grey_weights must be >= 0 and sum to 1"));
            }
            if let Some(p) = &e.centre_line {
                p.validate()
                    .map_err(|why| bad("auv.encoder", format!("centre_line: {why}")))?;
            }
            EncoderMeta::Pipeline(e)
        }
    };
    let normalization: NormalizationMeta = json(&map, "auv.normalization")?;
    let action: ActionMeta = json(&map, "auv.action")?;
    let mut meta = ModelMeta {
        task,
        version: map.get("auv.model_version").unwrap_or(&"").to_string(),
        encoder,
        normalization,
        action,
        hidden: 0,
    };
    check_action(&meta.action)?;
    let graph = model.graph.as_ref();
    let inputs: Vec<&pb::ValueInfoProto> = graph
        .map(|g| {
            // Initializers may be listed as inputs in older IR versions.
            let init: Vec<&str> = g.initializer.iter().map(|t| t.name.as_str()).collect();
            g.input
                .iter()
                .filter(|i| !init.contains(&i.name.as_str()))
                .collect()
        })
        .unwrap_or_default();
    let outputs: Vec<&pb::ValueInfoProto> =
        graph.map(|g| g.output.iter().collect()).unwrap_or_default();
    // The state size comes from h_in's last dimension.
    meta.hidden = inputs
        .iter()
        .find(|i| i.name == "h_in")
        .and_then(|i| describe(i).1)
        .and_then(|s| s.last().copied())
        .unwrap_or(0);
    check_values("input", &meta.inputs(), &inputs)?;
    check_values("output", &meta.outputs(), &outputs)?;
    if let Some(g) = graph {
        check_wired(g)?;
    }
    check_stats("sensor", &meta.normalization.sensor, meta.sensor_len())?;
    check_stats("motion", &meta.normalization.motion, meta.motion_len())?;
    if !(meta.normalization.clip.is_finite() && meta.normalization.clip > 0.0) {
        return Err(bad("auv.normalization", "clip must be > 0"));
    }
    Ok(meta)
}

fn check_planner(p: &PlannerMeta, e: &ObstacleEncoderMeta) -> Result<(), ContractError> {
    let why = if e.beacon.is_none() {
        "a planner needs the beacon input (it locates the waypoint from the fixes)"
    } else if p.beam_bearings_deg.len() != e.beams {
        "planner beam_bearings_deg must give one bearing per beam"
    } else if !(p.sonar_mount_flu_m.iter())
        .chain(&p.beam_bearings_deg)
        .all(|v| v.is_finite())
    {
        "planner sonar_mount_flu_m and beam_bearings_deg must be finite"
    } else if !(p.echo_max_m.is_finite() && p.echo_max_m > 0.0) {
        "planner echo_max_m must be > 0"
    } else if ![p.beacon_range_std_m, p.beacon_bearing_std_deg]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0)
    {
        "planner beacon_range_std_m and beacon_bearing_std_deg must be >= 0"
    } else {
        return Ok(());
    };
    Err(bad("auv.encoder", why))
}

fn check_action(a: &ActionMeta) -> Result<(), ContractError> {
    if a.names.is_empty() {
        return Err(bad("auv.action", "names must list at least one action"));
    }
    if a.thrusters.len() != THRUSTERS {
        return Err(bad(
            "auv.action",
            format!(
                "thrusters must have {THRUSTERS} rows (one per thruster), found {}",
                a.thrusters.len()
            ),
        ));
    }
    for (i, row) in a.thrusters.iter().enumerate() {
        if row.len() != a.names.len() || row.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "auv.action",
                format!(
                    "thruster row {i} must have {} finite values (one per action)",
                    a.names.len()
                ),
            ));
        }
    }
    Ok(())
}

fn check_stats(name: &str, s: &Stats, len: usize) -> Result<(), ContractError> {
    let ok_len = |n: usize| n == 1 || n == len;
    if !ok_len(s.mean.len()) || s.mean.len() != s.std.len() {
        return Err(bad(
            "auv.normalization",
            format!(
                "{name}: mean and std need 1 or {len} values each, found {} and {}",
                s.mean.len(),
                s.std.len()
            ),
        ));
    }
    if s.mean.iter().any(|m| !m.is_finite()) || s.std.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(bad(
            "auv.normalization",
            format!("{name}: mean finite and std > 0"),
        ));
    }
    Ok(())
}

/// Every graph output is some node's output, a graph input or an initializer (tract
/// panics on one that is not, instead of refusing the file).
fn check_wired(g: &pb::GraphProto) -> Result<(), ContractError> {
    let defined = |name: &str| {
        g.node.iter().any(|n| n.output.iter().any(|o| o == name))
            || g.input.iter().any(|i| i.name == name)
            || g.initializer.iter().any(|t| t.name == name)
    };
    match g.output.iter().find(|o| !defined(&o.name)) {
        Some(o) => Err(ContractError::Unwired {
            name: o.name.clone(),
        }),
        None => Ok(()),
    }
}

fn check_values(
    kind: &'static str,
    expected: &[(&'static str, Vec<usize>)],
    found: &[&pb::ValueInfoProto],
) -> Result<(), ContractError> {
    let names: Vec<String> = found.iter().map(|v| v.name.clone()).collect();
    let want: Vec<String> = expected.iter().map(|e| e.0.to_owned()).collect();
    if names != want {
        return Err(ContractError::Names {
            kind,
            expected: want,
            found: names,
        });
    }
    for ((name, shape), v) in expected.iter().zip(found) {
        let (text, known) = describe(v);
        if known.as_ref() != Some(shape) {
            return Err(ContractError::Shape {
                kind,
                name: (*name).to_owned(),
                expected: shape.clone(),
                found: text,
            });
        }
    }
    Ok(())
}
