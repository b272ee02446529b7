//! Rewards of the paper's two tasks and the image processing behind the pipeline one.
//!
//! - [`extractor`]: the pipe's centre line from one camera frame (paper section
//!   IV.C.1, Fig. 5): [`blur`], [`canny`] and [`hough`] with OpenCV's conventions,
//!   written so the hot loops vectorise ([`auv_msgs::simd`] picks AVX2 at run time), then the
//!   angle histogram of [`centre_line`].
//! - [`reward`]: eq. 5-6 (obstacle avoidance) and eq. 7 (pipeline following), and the
//!   approach term of the beacon models (beyond the paper).
//! - [`overlay`]: the debug image (edges and lines drawn over the frame).
//!
//! - [`core`]: reward_node's rules (which twist, events and fixes a reward uses, and
//!   when none is given) as a state machine with time injected; [`progress`]: its
//!   progress line.
//!
//! Pure and deterministic: reward_node only moves messages between DDS and
//! [`core::RewardCore`]; the trainer calls the rewards in-process.

pub mod band;
pub mod blur;
pub mod canny;
pub mod centre_line;
pub mod config;
pub mod core;
pub mod extractor;
pub mod hough;
pub mod overlay;
pub mod progress;
pub mod reward;

pub use centre_line::{CentreLine, CentreLineParams};
pub use config::{ConfigError, RewardConfig};
pub use extractor::{Extraction, Extractor, ExtractorParams, ParamError, StageTimes};
