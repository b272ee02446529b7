//! The message types this stack knows (those of auv_msgs, COLA2's included), by ROS type name, so that
//! code handed a type name at run time (a bag's schema, a discovered topic) can reach
//! the static type: decoding checks here, typed publishers and subscribers in the
//! binaries, all through one list.

use auv_msgs::{RosMessage, builtin_interfaces, geometry_msgs as g, nav_msgs, rosgraph_msgs};
use auv_msgs::{auv, cola2_msgs as c, sensor_msgs as s, std_msgs, tf2_msgs};

/// Code generic over a message type, run for a type named at run time.
pub trait TypeVisitor {
    type Output;
    fn visit<M: RosMessage>(self) -> Self::Output;
}

macro_rules! known_types {
    ($($ty:ty),* $(,)?) => {
        /// Every message type name (`pkg/msg/Type`) [`visit`] accepts.
        pub fn known_type_names() -> Vec<&'static str> {
            vec![$(<$ty as RosMessage>::TYPE_NAME),*]
        }

        /// Runs `visitor` with the static type named `type_name` (`pkg/msg/Type` or
        /// `pkg/Type`); `None` for a type this stack does not know.
        pub fn visit<V: TypeVisitor>(type_name: &str, visitor: V) -> Option<V::Output> {
            let full = normalize(type_name);
            $(if full == <$ty as RosMessage>::TYPE_NAME {
                return Some(visitor.visit::<$ty>());
            })*
            None
        }
    };
}

known_types! {
    builtin_interfaces::Time,
    builtin_interfaces::Duration,
    std_msgs::Header,
    std_msgs::Float32,
    std_msgs::UInt32,
    std_msgs::String,
    std_msgs::MultiArrayDimension,
    std_msgs::MultiArrayLayout,
    std_msgs::Float64MultiArray,
    g::Vector3,
    g::Quaternion,
    g::Point,
    g::PointStamped,
    g::Pose,
    g::PoseWithCovariance,
    g::Twist,
    g::TwistStamped,
    g::TwistWithCovariance,
    g::Wrench,
    g::WrenchStamped,
    g::Transform,
    g::TransformStamped,
    nav_msgs::Odometry,
    s::Imu,
    s::FluidPressure,
    s::LaserScan,
    s::Range,
    s::Image,
    s::RegionOfInterest,
    s::CameraInfo,
    rosgraph_msgs::Clock,
    tf2_msgs::TFMessage,
    auv::RewardTerm,
    auv::Reward,
    auv::CenterLine,
    auv::EpisodeEvent,
    auv::PolicyStep,
    auv::ModelChunk,
    auv::ExperienceBatch,
    auv::WorkerHello,
    auv::WorkerAssignment,
    c::DecimalLatLon,
    c::Ned,
    c::Rpy,
    c::NavSts,
    c::Setpoints,
    c::Bool6Axis,
    c::GoalDescriptor,
    c::BodyVelocityReq,
    c::BodyForceReq,
}

/// `pkg/Type` -> `pkg/msg/Type`; other forms unchanged.
pub fn normalize(type_name: &str) -> String {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts[..] {
        [pkg, ty] => format!("{pkg}/msg/{ty}"),
        _ => type_name.to_owned(),
    }
}

/// Whether `type_name` is one of [`known_type_names`].
pub fn is_known(type_name: &str) -> bool {
    struct Known;
    impl TypeVisitor for Known {
        type Output = ();
        fn visit<M: RosMessage>(self) {}
    }
    visit(type_name, Known).is_some()
}

/// Decodes `payload` as `type_name` and drops it: `None` for an unknown type,
/// otherwise whether the bytes are a valid message of that type.
pub fn check_payload(type_name: &str, payload: &[u8]) -> Option<Result<(), auv_msgs::CdrError>> {
    struct Check<'a>(&'a [u8]);
    impl TypeVisitor for Check<'_> {
        type Output = Result<(), auv_msgs::CdrError>;
        fn visit<M: RosMessage>(self) -> Self::Output {
            auv_msgs::decode::<M>(self.0).map(|_| ())
        }
    }
    visit(type_name, Check(payload))
}

/// The full `ros2msg` schema text rosbag2 would embed for `type_name`.
pub fn schema_text(type_name: &str) -> Result<String, auv_msgs::SchemaError> {
    auv_msgs::schema::full_text(&normalize(type_name))
}

/// Whether the first field of the type's definition is a `std_msgs/Header`, so its
/// CDR starts with the header stamp (publish time of record, as rosbag2 tools expect).
pub fn starts_with_header(type_name: &str) -> bool {
    let Ok(text) = auv_msgs::schema::definition(&normalize(type_name)) else {
        return false;
    };
    let first_field = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .find(|l| !l.is_empty() && !l.contains('='));
    matches!(
        first_field.and_then(|l| l.split_whitespace().next()),
        Some("std_msgs/Header" | "Header")
    )
}

/// The `header.stamp` of a CDR payload whose type starts with a header, in ns since
/// the epoch; `None` when the payload is too short or the encapsulation unknown.
pub fn header_stamp_nanos(payload: &[u8]) -> Option<u64> {
    let word = |at: usize| -> Option<[u8; 4]> { payload.get(at..at + 4)?.try_into().ok() };
    let (sec, nanosec) = match payload.get(..2)? {
        [0, 1] => (i32::from_le_bytes(word(4)?), u32::from_le_bytes(word(8)?)),
        [0, 0] => (i32::from_be_bytes(word(4)?), u32::from_be_bytes(word(8)?)),
        _ => return None,
    };
    let nanos = i64::from(sec) * 1_000_000_000 + i64::from(nanosec);
    u64::try_from(nanos).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_known_type_has_a_schema() {
        for name in known_type_names() {
            let text = schema_text(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!text.is_empty(), "{name}");
        }
    }

    #[test]
    fn header_detection_follows_the_definitions() {
        assert!(starts_with_header("nav_msgs/msg/Odometry"));
        assert!(starts_with_header("sensor_msgs/Image"));
        assert!(starts_with_header("auv_msgs/msg/Reward"));
        assert!(!starts_with_header("tf2_msgs/msg/TFMessage"));
        assert!(!starts_with_header("std_msgs/msg/Float64MultiArray"));
        assert!(!starts_with_header("rosgraph_msgs/msg/Clock"));
    }

    #[test]
    fn header_stamp_is_read_in_either_byte_order() {
        let mut odom = auv_msgs::nav_msgs::Odometry::default();
        odom.header.stamp = builtin_interfaces::Time {
            sec: 12,
            nanosec: 345,
        };
        let bytes = auv_msgs::encode(&odom).unwrap();
        assert_eq!(header_stamp_nanos(&bytes), Some(12_000_000_345));
        let be = [0, 0, 0, 0, 0, 0, 0, 12, 0, 0, 1, 89];
        assert_eq!(header_stamp_nanos(&be), Some(12_000_000_345));
        assert_eq!(header_stamp_nanos(&[0, 1, 0]), None);
    }

    #[test]
    fn unknown_types_are_refused() {
        assert!(!is_known("foo_msgs/msg/Bar"));
        assert!(check_payload("foo_msgs/msg/Bar", &[0, 1, 0, 0]).is_none());
        assert!(is_known("geometry_msgs/TwistStamped"));
    }
}
