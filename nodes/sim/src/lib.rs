//! Girona 500 simulator: thruster model, Fossen 6-DOF dynamics, worlds and episodes,
//! pure and deterministic given a seed. The `girona_sim` node wires it to topics; the
//! trainer steps it in-process.
//!
//! Inside, the dynamics use Fossen's NED (world) and FRD (body) frames; everything a
//! user sees (scenario files, ROS messages) is REP-103 ENU/FLU, converted in
//! [`frames`].

pub mod core;
pub mod current;
pub mod dynamics;
pub mod episode;
pub mod frames;
pub mod maze;
pub mod navigation;
pub mod navigator;
pub mod perturb;
pub mod pipe_gen;
pub mod ros;
pub mod scenario;
pub mod simulator;
pub mod thrusters;
pub mod vehicle;
pub mod velocity_controller;
pub mod world;

pub use auv_geometry as geometry;
pub use auv_geometry::geodesic;
pub use episode::{Ending, Event, EventKind};
pub use scenario::Scenario;
pub use simulator::{Command, Simulator};
pub use vehicle::Vehicle;

use std::path::{Path, PathBuf};

/// Why a vehicle, scenario or step was refused.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("cannot read {path}: {error}")]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("{path}: {error}")]
    Yaml {
        path: PathBuf,
        #[source]
        error: serde_yaml_ng::Error,
    },
    #[error("{path}: {error}")]
    File {
        path: PathBuf,
        #[source]
        error: Box<SimError>,
    },
    #[error("vehicle: {0}")]
    Vehicle(String),
    #[error("scenario: {0}")]
    Scenario(String),
    #[error("command refused: {0}")]
    Command(String),
    #[error("the state became NaN/inf at t = {time_s} s: check the vehicle parameters")]
    Diverged { time_s: f64 },
}

/// Reads a YAML file into a typed spec; serde's message names the field and line.
pub(crate) fn read_yaml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_owned(),
        error: e,
    })?;
    serde_yaml_ng::from_str(&text).map_err(|error| SimError::Yaml {
        path: path.to_owned(),
        error,
    })
}
