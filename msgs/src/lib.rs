//! ROS 2 (Jazzy) message types for the AUV stack, DDS-free.
//!
//! Every type has its fields in exactly the order of its Jazzy `.msg` file, so serde
//! with a CDR serializer gives the bytes `rclpy.serialization.serialize_message` gives.
//! Each type also knows its ROS type name and the full `ros2msg` schema text rosbag2
//! embeds in MCAP bags ([`RosMessage::schema_text`]), built from the `.msg` files
//! vendored under `ros/` (standard types), `msg/` (our own) and `cola2_msgs/msg/`
//! (COLA2's), so bags need no other source of schemas.

pub mod builtin_interfaces;
pub mod cdr;
pub mod cola2_msgs;
mod fixed_array;
pub mod geometry_msgs;
pub mod image;
#[cfg(feature = "files")]
pub mod image_file;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod schema;
pub mod sensor_frame;
pub mod sensor_msgs;
pub mod setpoints;
pub mod simd;
pub mod stamped;
pub mod std_msgs;
pub mod std_srvs;
pub mod tf2_msgs;
mod type_name;

pub mod auv;

pub use cdr::{CdrError, decode, encode};
pub use schema::SchemaError;
pub use stamped::Stamped;
pub use type_name::TypeName;

use serde::{Serialize, de::DeserializeOwned};

/// A ROS 2 message type: serde in `.msg` field order plus its ROS identity.
pub trait RosMessage: Serialize + DeserializeOwned + Clone + std::fmt::Debug + 'static {
    /// Full ROS type name, `pkg/msg/Type`, as rosbag2 and `ros2 topic info` show it.
    const TYPE_NAME: &'static str;

    /// Package, namespace and type of [`Self::TYPE_NAME`].
    fn type_name() -> TypeName {
        TypeName::parse(Self::TYPE_NAME)
    }

    /// The complete `ros2msg` definition (root text, then every dependency once,
    /// depth-first) exactly as rosbag2 writes it into an MCAP schema record.
    fn schema_text() -> Result<String, SchemaError> {
        schema::full_text(Self::TYPE_NAME)
    }
}

/// Implements [`RosMessage`] for a type whose definition is registered in
/// [`schema::DEFINITIONS`] under the same name.
macro_rules! ros_message {
    ($ty:ty, $name:literal) => {
        impl $crate::RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_message;
