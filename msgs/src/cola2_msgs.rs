//! COLA2's messages (`cola2_msgs/msg/*.msg`, package `cola2_msgs`): the navigation a
//! Girona 500's navigator publishes and the requests its controller takes, field for
//! field as COLA2 defines them (each `.msg` under `cola2_msgs/msg/` names its source).
//! COLA2's frames: positions NED (depth positive down), orientations as fixed-axis
//! roll, pitch and yaw in that frame (yaw clockwise from north), and body velocities
//! and requests in the vehicle's forward-right-down frame. (The request `.msg` files
//! still say forward-left-up, an old comment: COLA2 missions dive with a positive
//! `twist.linear.z`, and its base_link is forward-right-down.)

use crate::geometry_msgs::{Point, Twist, Wrench};
use crate::ros_message;
use crate::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// Latitude and longitude, decimal degrees.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DecimalLatLon {
    pub latitude: f64,
    pub longitude: f64,
}
ros_message!(DecimalLatLon, "cola2_msgs/msg/DecimalLatLon");

/// A position (m) or velocity in the right-handed NED frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Ned {
    pub north: f64,
    pub east: f64,
    /// Down, positive towards the centre of the earth.
    pub depth: f64,
}
ros_message!(Ned, "cola2_msgs/msg/NED");

/// Fixed-axis roll, pitch and yaw in the NED frame (rad, or rad/s as a rate).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Rpy {
    pub roll: f32,
    pub pitch: f32,
    /// Clockwise about down, looking down: from north towards east.
    pub yaw: f32,
}
ros_message!(Rpy, "cola2_msgs/msg/RPY");

/// The navigator's estimate (`navigator/navigation`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NavSts {
    pub header: Header,
    pub global_position: DecimalLatLon,
    pub origin: DecimalLatLon,
    /// Position from `origin`, m.
    pub position: Ned,
    /// Height over the seabed, m (COLA2 reads a negative value as unknown).
    pub altitude: f32,
    /// Body velocities (forward, right, down), m/s.
    pub body_velocity: Point,
    pub orientation: Rpy,
    pub orientation_rate: Rpy,
    pub position_variance: Ned,
    pub orientation_variance: Rpy,
}
ros_message!(NavSts, "cola2_msgs/msg/NavSts");

/// Raw thruster setpoints in [-1, 1] (`controller/thruster_setpoints`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Setpoints {
    pub header: Header,
    pub setpoints: Vec<f64>,
}
ros_message!(Setpoints, "cola2_msgs/msg/Setpoints");

/// Axes a request leaves alone, in the body frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Bool6Axis {
    pub x: bool,
    pub y: bool,
    pub z: bool,
    pub roll: bool,
    pub pitch: bool,
    pub yaw: bool,
}
ros_message!(Bool6Axis, "cola2_msgs/msg/Bool6Axis");

/// Who asks, and how urgently: of two live requests the higher priority wins.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GoalDescriptor {
    pub requester: String,
    pub priority: u32,
}
ros_message!(GoalDescriptor, "cola2_msgs/msg/GoalDescriptor");

impl GoalDescriptor {
    pub const PRIORITY_TELEOPERATION_LOW: u32 = 0;
    pub const PRIORITY_SAFETY_LOW: u32 = 5;
    pub const PRIORITY_NORMAL: u32 = 10;
    pub const PRIORITY_SAFETY: u32 = 30;
    pub const PRIORITY_TELEOPERATION: u32 = 40;
    pub const PRIORITY_SAFETY_HIGH: u32 = 50;
    pub const PRIORITY_TELEOPERATION_HIGH: u32 = 60;
}

/// A body-frame velocity request (`controller/body_velocity_req`), m/s and rad/s,
/// forward-right-down.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyVelocityReq {
    pub header: Header,
    pub goal: GoalDescriptor,
    pub twist: Twist,
    pub disable_axis: Bool6Axis,
}
ros_message!(BodyVelocityReq, "cola2_msgs/msg/BodyVelocityReq");

/// A body-frame force request (`controller/body_force_req`), each axis in [-1, 1],
/// forward-right-down.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyForceReq {
    pub header: Header,
    pub goal: GoalDescriptor,
    pub wrench: Wrench,
    pub disable_axis: Bool6Axis,
}
ros_message!(BodyForceReq, "cola2_msgs/msg/BodyForceReq");
