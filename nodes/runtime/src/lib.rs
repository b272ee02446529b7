//! What every node process of the AUV stack needs, in one place: ROS 2 argument and
//! parameter conventions, domain and loopback-only discovery from the environment,
//! QoS presets, sim time from /clock, logging to stderr and /rosout, service servers
//! and clients, and clean shutdown on SIGINT/SIGTERM. Node binaries are thin shells
//! over a library plus this.

pub mod args;
pub mod clock;
pub mod discovery;
pub mod feed;
mod gaps;
mod latest;
pub mod logging;
pub mod names;
mod node;
pub mod params;
pub mod qos;
pub mod recv_delay;
mod service;
pub mod shutdown;
mod switch;

pub use args::{ArgsError, RosArgs};
pub use auv_timing::{Throttle, held_back, supersedes};
pub use clock::NodeClock;
pub use discovery::{DiscoveryRange, EnvError, RosEnv};
pub use gaps::SequenceGaps;
pub use latest::Latest;
pub use names::NameError;
pub use node::{DELIVERY_WAIT, NodeConfig, Publisher, RosNode, SampleInfo, Subscriber};
pub use params::{ParamError, ParamSpec};
pub use ros2_client::{ParameterValue, QosProfile};
pub use service::{RequestId, RosService, ServiceClient, ServiceServer};
pub use shutdown::Shutdown;
pub use switch::Switch;

/// Why a node could not start or a topic or service operation failed.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("command line: {0}")]
    Args(#[from] ArgsError),
    #[error("environment: {0}")]
    Env(#[from] EnvError),
    #[error("{0}")]
    Param(#[from] ParamError),
    #[error("{0}")]
    Name(#[from] NameError),
    #[error("cannot install signal handlers or threads: {0}")]
    Signals(#[source] std::io::Error),
    #[error("DDS: {0}")]
    Middleware(String),
    #[error("publishing on {topic}: {reason}")]
    Publish { topic: String, reason: String },
    #[error("receiving {type_name} on {topic}: {reason}")]
    Receive {
        topic: String,
        type_name: &'static str,
        reason: String,
    },
    #[error("service {service}: {action}: {reason}")]
    Service {
        service: String,
        action: &'static str,
        reason: String,
    },
    #[error("service {service}: no server matched within {:.1} s", .waited.as_secs_f64())]
    ServiceUnavailable {
        service: String,
        waited: std::time::Duration,
    },
    #[error("service {service}: no response within {:.1} s", .timeout.as_secs_f64())]
    ServiceTimeout {
        service: String,
        timeout: std::time::Duration,
    },
}

impl From<ros2_client::CreateError> for RuntimeError {
    fn from(e: ros2_client::CreateError) -> Self {
        RuntimeError::Middleware(e.to_string())
    }
}
