//! The underwater camera: a down-forward looking rgb8 camera over a seabed with a
//! pipeline (paper section IV.C), rendered by ray casting against the seabed plane
//! and the pipe's cylinders, then passed through a water model (per-channel
//! attenuation, backscatter, colour cast), marine snow, blur and sensor noise.
//!
//! - [`CameraConfig`]: the vehicle file's `sensors.camera` entry (resolution, field of
//!   view, mount, rate, noise, blur) and the ROS `CameraInfo` it implies.
//! - [`Appearance`]: the scenario's `appearance` mapping (water, light, seabed, snow,
//!   the camera link's degradation)
//!   and its seeded per-episode randomisation, [`Appearance::for_episode`].
//! - [`Renderer`]: built once per camera; [`Renderer::render`] draws one frame and
//!   returns the [`GroundTruth`] centre line of the pipe in Hough (rho, theta) form.
//!
//! Files: `config` (the sensor), `appearance` and `randomize` (the look and its
//! per-episode draw), `pipe_surface` (joints, anodes, wrapping and growth on the
//! pipe), `projection` (intrinsics, mount, optical frame), `scene` (the
//! pipe's cylinders, their image bands and shadow), `texture` (sediment),
//! `effects/` (water and light, snow, blur, encoding and noise, the camera's
//! resolution, chroma subsampling and JPEG), `ground_truth`,
//! `render` (the per-row passes that tie them together).
//!
//! Frames: the world is ENU, the vehicle attitude rotates body FLU to world ENU, the
//! camera mount is given in body FRD like the rest of the vehicle file, and images
//! are in the REP-103 optical frame `camera_optical` (z forward, x right, y down).

mod appearance;
mod config;
mod effects;
mod ground_truth;
mod pipe_surface;
mod projection;
mod randomize;
mod render;
mod scene;
mod texture;

#[cfg(test)]
mod tests;

pub use appearance::{
    Appearance, BackscatterLook, Chroma, Degradation, LightLook, MarineSnowLook, MountError,
    PipeLook, SeabedLook, WaterLook,
};
pub use config::{CameraConfig, ENCODING_RGB8};
pub use ground_truth::{GroundTruth, MIN_VISIBLE_PX};
pub use pipe_surface::{BandsLook, GrowthLook, PipeSurface, WrapLook};
pub use projection::{CameraPose, Intrinsics};
pub use randomize::{LightMode, PipeColor, Randomize, Range, SeabedType};
pub use render::Renderer;

/// What can be wrong with a camera configuration or an appearance.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// The YAML does not have the expected shape (unknown key, wrong type).
    #[error("{section}: {source}")]
    Parse {
        /// Which YAML section, e.g. `sensors.camera` or `appearance`.
        section: &'static str,
        source: serde_yaml_ng::Error,
    },
    /// A value is out of its range.
    #[error("{field}: {reason}")]
    Invalid {
        /// The full key, e.g. `sensors.camera.width`.
        field: String,
        reason: String,
    },
}

impl CameraError {
    fn invalid(field: impl Into<String>, reason: impl Into<String>) -> CameraError {
        CameraError::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
