//! COLA2's messages (`cola2_msgs/msg/*.msg`, package `cola2_msgs`): the navigation a
//! Girona 500's navigator publishes and the requests its controller takes, field for
//! field as COLA2 defines them (each `.msg` under `cola2_msgs/msg/` names its source).
//! COLA2's frames: positions NED (depth positive down), orientations as fixed-axis
//! roll, pitch and yaw in that frame (yaw clockwise from north), and body velocities
//! and requests in the vehicle's forward-right-down frame. (The request `.msg` files
//! still say forward-left-up, an old comment: COLA2 missions dive with a positive
//! `twist.linear.z`, and its base_link is forward-right-down.)

use crate::geometry_msgs::{Point, Quaternion, Twist, TwistStamped, Vector3, Wrench};
use crate::ros_message;
use crate::sensor_msgs::Imu;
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
/// forward-right-down: COLA2's body frame, as NavSts's body velocity. (The .msg's
/// note of ROS's forward-left-up came with the definition from Heriot-Watt's
/// auv_msgs; we read the axes as COLA2's navigator and controller use them.)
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

/// Fixed-axis roll, pitch, yaw (rad) as a quaternion: yaw about z, then pitch about
/// y, then roll about x.
fn quaternion_zyx(roll: f64, pitch: f64, yaw: f64) -> Quaternion {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    Quaternion {
        x: sr * cp * cy - cr * sp * sy,
        y: cr * sp * cy + sr * cp * sy,
        z: cr * cp * sy - sr * sp * cy,
        w: cr * cp * cy + sr * sp * sy,
    }
}

impl NavSts {
    /// The body velocities and rates as `dvl/twist` carries them (base_link FLU, m/s
    /// and rad/s). A NaN body velocity (the navigator has lost it) stays NaN.
    pub fn twist_flu(&self) -> TwistStamped {
        let (v, w) = (&self.body_velocity, &self.orientation_rate);
        TwistStamped {
            header: self.header.clone(),
            twist: Twist {
                linear: Vector3 {
                    x: v.x,
                    y: -v.y,
                    z: -v.z,
                },
                angular: Vector3 {
                    x: f64::from(w.roll),
                    y: -f64::from(w.pitch),
                    z: -f64::from(w.yaw),
                },
            },
        }
    }

    /// The orientation and rates as `imu/data` carries them: base_link (FLU) in an ENU
    /// world, so roll stays, pitch changes sign and the heading is measured from east,
    /// anticlockwise. Covariances from the variances; no acceleration (its covariance's
    /// first element -1, as sensor_msgs/Imu marks a field it does not have).
    pub fn imu_enu(&self) -> Imu {
        let o = &self.orientation;
        let yaw_enu = std::f64::consts::FRAC_PI_2 - f64::from(o.yaw);
        let var = &self.orientation_variance;
        let mut no_acceleration = [0.0; 9];
        no_acceleration[0] = -1.0;
        Imu {
            header: self.header.clone(),
            orientation: quaternion_zyx(f64::from(o.roll), -f64::from(o.pitch), yaw_enu),
            orientation_covariance: [
                f64::from(var.roll),
                0.0,
                0.0,
                0.0,
                f64::from(var.pitch),
                0.0,
                0.0,
                0.0,
                f64::from(var.yaw),
            ],
            angular_velocity: self.twist_flu().twist.angular,
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: Vector3::default(),
            linear_acceleration_covariance: no_acceleration,
        }
    }
}
