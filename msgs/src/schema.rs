//! Full `ros2msg` schema text in rosbag2's layout.
//!
//! rosbag2 (rosbag2_cpp `LocalMessageDefinitionSource`) writes the root `.msg` file
//! verbatim, then for each dependency not yet written, depth-first and in sorted
//! order of the dependency names found in each text: a newline, a line of 80 `=`,
//! `MSG: pkg/Type`, and that type's text. Field types without a package are in the
//! package of the text that names them. This module does the same over the `.msg`
//! files compiled into the crate, so our bags carry the same schemas as rosbag2's.

use std::collections::{BTreeSet, HashSet};

/// Why a schema could not be assembled.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SchemaError {
    #[error("no message definition for {0}")]
    Unknown(String),
    #[error("type name {0:?} is not of the form pkg/Type or pkg/msg/Type")]
    BadName(String),
}

/// Primitive field types of the `.msg` language (they have no definition).
const PRIMITIVES: [&str; 14] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

macro_rules! definitions {
    ($($dir:literal: $pkg:literal / $ns:literal / $ty:literal),* $(,)?) => {
        /// Every definition compiled in: (package, namespace, type, `.msg` text).
        pub const DEFINITIONS: &[(&str, &str, &str, &str)] = &[
            $(($pkg, $ns, $ty, include_str!(concat!("../", $dir, "/", $ty, ".msg"))),)*
        ];
    };
}

definitions! {
    "ros/builtin_interfaces/msg": "builtin_interfaces"/"msg"/"Time",
    "ros/builtin_interfaces/msg": "builtin_interfaces"/"msg"/"Duration",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"Header",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"Float32",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"Float64MultiArray",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"MultiArrayLayout",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"MultiArrayDimension",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"UInt32",
    "ros/std_msgs/msg": "std_msgs"/"msg"/"String",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Vector3",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Quaternion",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Point",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"PointStamped",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Pose",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"PoseWithCovariance",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Twist",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"TwistStamped",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"TwistWithCovariance",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Wrench",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"WrenchStamped",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"Transform",
    "ros/geometry_msgs/msg": "geometry_msgs"/"msg"/"TransformStamped",
    "ros/nav_msgs/msg": "nav_msgs"/"msg"/"Odometry",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"Imu",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"FluidPressure",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"LaserScan",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"Range",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"Image",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"CameraInfo",
    "ros/sensor_msgs/msg": "sensor_msgs"/"msg"/"RegionOfInterest",
    "ros/rosgraph_msgs/msg": "rosgraph_msgs"/"msg"/"Clock",
    "ros/tf2_msgs/msg": "tf2_msgs"/"msg"/"TFMessage",
    "ros/std_srvs/srv": "std_srvs"/"srv"/"Trigger_Request",
    "ros/std_srvs/srv": "std_srvs"/"srv"/"Trigger_Response",
    "msg": "auv_msgs"/"msg"/"RewardTerm",
    "msg": "auv_msgs"/"msg"/"Reward",
    "msg": "auv_msgs"/"msg"/"CenterLine",
    "msg": "auv_msgs"/"msg"/"EpisodeEvent",
    "msg": "auv_msgs"/"msg"/"PolicyStep",
    "msg": "auv_msgs"/"msg"/"ModelChunk",
    "msg": "auv_msgs"/"msg"/"ExperienceBatch",
    "msg": "auv_msgs"/"msg"/"WorkerHello",
    "msg": "auv_msgs"/"msg"/"WorkerAssignment",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"DecimalLatLon",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"NED",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"RPY",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"NavSts",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"Setpoints",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"Bool6Axis",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"GoalDescriptor",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"BodyVelocityReq",
    "cola2_msgs/msg": "cola2_msgs"/"msg"/"BodyForceReq",
}

/// Splits `pkg/Type` or `pkg/ns/Type` into (package, namespace, type).
fn split(name: &str) -> Result<(&str, &str, &str), SchemaError> {
    let parts: Vec<&str> = name.split('/').collect();
    let valid = |s: &str| s.chars().next().is_some_and(|c| c.is_ascii_alphabetic());
    match parts[..] {
        [pkg, ty] if valid(pkg) && valid(ty) => Ok((pkg, "msg", ty)),
        [pkg, ns, ty] if valid(pkg) && valid(ns) && valid(ty) => Ok((pkg, ns, ty)),
        _ => Err(SchemaError::BadName(name.to_owned())),
    }
}

/// The `.msg` text of a type, by `pkg/Type` or `pkg/msg/Type`.
pub fn definition(name: &str) -> Result<&'static str, SchemaError> {
    let (pkg, ns, ty) = split(name)?;
    DEFINITIONS
        .iter()
        .find(|(p, n, t, _)| *p == pkg && *n == ns && *t == ty)
        .map(|(_, _, _, text)| *text)
        .ok_or_else(|| SchemaError::Unknown(name.to_owned()))
}

/// Names (`pkg/Type`) of the non-primitive field types a `.msg` text refers to,
/// sorted, as rosbag2's dependency parser finds them: the first word of each line,
/// less any array suffix, when whitespace follows it.
pub fn dependencies(text: &str, package: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|line| {
            let line = line.trim_start();
            let end = line.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/'))?;
            let (word, rest) = line.split_at(end);
            let rest = match rest.strip_prefix('[') {
                Some(array) => &array[array.find(']')? + 1..],
                None => rest,
            };
            let followed_by_space = rest.starts_with(char::is_whitespace);
            (!word.is_empty() && followed_by_space && !PRIMITIVES.contains(&word)).then(|| {
                match word.contains('/') {
                    true => word.to_owned(),
                    false => format!("{package}/{word}"),
                }
            })
        })
        .collect()
}

/// The complete definition of `root` (`pkg/msg/Type`) in rosbag2's `ros2msg` layout.
pub fn full_text(root: &str) -> Result<String, SchemaError> {
    let mut seen = HashSet::new();
    append(root, &mut seen)
}

fn append(name: &str, seen: &mut HashSet<String>) -> Result<String, SchemaError> {
    let text = definition(name)?;
    let (package, _, _) = split(name)?;
    let mut out = text.to_owned();
    for dependency in dependencies(text, package) {
        if seen.insert(dependency.clone()) {
            out.push('\n');
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(&dependency);
            out.push('\n');
            out.push_str(&append(&dependency, seen)?);
        }
    }
    Ok(out)
}
