//! Bags: rosbag2-compatible MCAP writer and reader (rosbag2_storage_mcap's Jazzy
//! layout), so `ros2 bag`, rosbags, Foxglove and the Python `mcap` readers open what
//! we record and we replay what they wrote. The `bag_record`, `bag_play` and
//! `bag_info` binaries are thin shells over it (`recorder`, `playback`); its DDS side
//! (`ros`, `recorder`) is the `ros` feature.

pub mod check;
mod error;
pub mod metadata;
pub mod playback;
pub mod qos;
pub mod reader;
mod record_bounds;
#[cfg(feature = "ros")]
pub mod recorder;
pub mod reindex;
#[cfg(feature = "ros")]
pub mod ros;
pub mod sample;
mod scan;
pub mod threaded;
pub mod type_hash;
pub mod types;
pub mod writer;

pub use check::{BadMessage, CheckReport, check_bag};
pub use error::{BagError, Problem};
pub use metadata::BagMetadata;
pub use qos::QosProfile;
pub use reader::{BagMessage, BagReader, ReadReport, TopicSummary};
pub use scan::ChannelInfo;
pub use threaded::ThreadedWriter;
pub use writer::{BagWriter, Compression, TopicId, TopicSpec, WriterOptions};
