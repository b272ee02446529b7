//! The simulator's state as the ROS messages girona_sim publishes (REP-103: world ENU,
//! body FLU; COLA2's NavSts in its NED and FRD), and commands from ROS messages. Plain data: no DDS here.

use crate::episode::{Event, EventKind};
use crate::frames;
use crate::navigator::{Estimate, LatLon};
use crate::simulator::Simulator;
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cola2_msgs::{DecimalLatLon, NavSts, Ned, Rpy};
use auv_msgs::geometry_msgs::{
    Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, TwistStamped,
    TwistWithCovariance, Vector3, WrenchStamped,
};
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::sensor_msgs::{FluidPressure, Imu};
use auv_msgs::std_msgs::Header;
use auv_msgs::tf2_msgs::TFMessage;
use nalgebra as na;

/// Frame ids of one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// The world frame, ENU.
    pub world: String,
    /// The body frame, FLU.
    pub base_link: String,
}

impl Frames {
    /// `world` and `<robot>/base_link`.
    pub fn for_robot(robot: &str) -> Frames {
        Frames {
            world: "world".into(),
            base_link: format!("{robot}/base_link"),
        }
    }
}

pub fn stamp(time_ns: u64) -> Time {
    Time::from_nanos(time_ns as i64)
}

fn vector(v: &na::Vector3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quaternion(q: &na::UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn twist(sim: &Simulator) -> Twist {
    let t = sim.twist_flu();
    Twist {
        linear: vector(&t.fixed_rows::<3>(0).into_owned()),
        angular: vector(&t.fixed_rows::<3>(3).into_owned()),
    }
}

fn header(sim: &Simulator, frame: &str) -> Header {
    Header::new(stamp(sim.time_ns()), frame)
}

/// Ground truth: pose of base_link in world, twist in base_link (REP-105).
pub fn odometry(sim: &Simulator, frames: &Frames) -> Odometry {
    let p = sim.position_enu();
    Odometry {
        header: header(sim, &frames.world),
        child_frame_id: frames.base_link.clone(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                },
                orientation: quaternion(&sim.attitude_enu()),
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            twist: twist(sim),
            covariance: [0.0; 36],
        },
    }
}

/// The DVL's body velocities (u, v, w) with the AHRS gyros' (p, q, r), in base_link,
/// as a DVL plus gyro report them. A ping without bottom lock has NaN velocities:
/// TwistStamped has no covariance to set to -1, COLA2's way of marking an invalid
/// DVL measurement so it is disregarded.
pub fn dvl(sim: &Simulator, frames: &Frames) -> TwistStamped {
    let r = sim.navigation();
    TwistStamped {
        header: header(sim, &frames.base_link),
        twist: Twist {
            linear: vector(&r.dvl.unwrap_or(na::Vector3::repeat(f64::NAN))),
            angular: vector(&r.ahrs.angular_velocity),
        },
    }
}

/// The AHRS: orientation (base_link in world), angular velocity and specific force,
/// with the covariances its model implies (zero when it reads ideally).
pub fn imu(sim: &Simulator, frames: &Frames) -> Imu {
    let r = sim.navigation();
    let diagonal = |d: [f64; 3]| [d[0], 0.0, 0.0, 0.0, d[1], 0.0, 0.0, 0.0, d[2]];
    let (orientation, gyro, accel) = match sim.navigation_sensors().ahrs() {
        Some(a) => {
            let c = a.config();
            let accel = c.accel_noise_std_m_s2.powi(2);
            (
                diagonal(c.orientation_variance()),
                diagonal([c.gyro_variance(); 3]),
                diagonal([accel; 3]),
            )
        }
        None => ([0.0; 9], [0.0; 9], [0.0; 9]),
    };
    Imu {
        header: header(sim, &frames.base_link),
        orientation: quaternion(&r.ahrs.orientation),
        orientation_covariance: orientation,
        angular_velocity: vector(&r.ahrs.angular_velocity),
        angular_velocity_covariance: gyro,
        linear_acceleration: vector(&(sim.specific_force_flu() + r.ahrs.accel_error)),
        linear_acceleration_covariance: accel,
    }
}

/// The pressure sensor's reading at this step, if one is due (frame: base_link; the
/// sensor is taken to sit at the body origin).
pub fn pressure(sim: &Simulator, frames: &Frames) -> Option<FluidPressure> {
    let p = sim.navigation().pressure_pa?;
    let sensor = sim.navigation_sensors().pressure()?;
    Some(FluidPressure {
        header: header(sim, &frames.base_link),
        fluid_pressure: p,
        variance: sensor.config().noise_std_pa.powi(2),
    })
}

/// The navigator's estimate as COLA2's `navigator/navigation` (header frame: base_link).
pub fn nav_sts(e: &Estimate, frames: &Frames) -> NavSts {
    let ll = |p: &LatLon| DecimalLatLon {
        latitude: p.latitude_deg,
        longitude: p.longitude_deg,
    };
    let ned = |v: &na::Vector3<f64>| Ned {
        north: v.x,
        east: v.y,
        depth: v.z,
    };
    let rpy = |v: &na::Vector3<f64>| Rpy {
        roll: v.x as f32,
        pitch: v.y as f32,
        yaw: v.z as f32,
    };
    NavSts {
        header: Header::new(stamp(e.time_ns), &frames.base_link),
        global_position: ll(&e.global),
        origin: ll(&e.origin),
        position: ned(&e.position_ned_m),
        altitude: e.altitude_m as f32,
        body_velocity: Point {
            x: e.velocity_frd_m_s.x,
            y: e.velocity_frd_m_s.y,
            z: e.velocity_frd_m_s.z,
        },
        orientation: rpy(&e.orientation_rpy_rad),
        orientation_rate: rpy(&e.rates_frd_rad_s),
        position_variance: ned(&e.position_variance_m2),
        orientation_variance: rpy(&e.orientation_variance_rad2),
    }
}

/// world -> base_link.
pub fn tf(sim: &Simulator, frames: &Frames) -> TFMessage {
    let p = sim.position_enu();
    TFMessage {
        transforms: vec![TransformStamped {
            header: header(sim, &frames.world),
            child_frame_id: frames.base_link.clone(),
            transform: Transform {
                translation: vector(&p),
                rotation: quaternion(&sim.attitude_enu()),
            },
        }],
    }
}

pub fn clock(sim: &Simulator) -> Clock {
    Clock {
        clock: stamp(sim.time_ns()),
    }
}

/// The `auv_msgs/EpisodeEvent` code of an event kind.
pub fn event_kind(kind: EventKind) -> u8 {
    match kind {
        EventKind::Reset => EpisodeEvent::RESET,
        EventKind::WaypointReached => EpisodeEvent::WAYPOINT_REACHED,
        EventKind::Collision => EpisodeEvent::COLLISION,
        EventKind::Timeout => EpisodeEvent::TIMEOUT,
        EventKind::Done => EpisodeEvent::DONE,
        EventKind::PipelineLost => EpisodeEvent::PIPELINE_LOST,
    }
}

pub fn event(e: &Event, frames: &Frames) -> EpisodeEvent {
    EpisodeEvent {
        header: Header::new(stamp(e.time_ns), &frames.world),
        kind: event_kind(e.kind),
        waypoint_index: e.waypoint_index,
        episode_id: e.episode_id,
    }
}

/// A base_link (FLU) wrench as the dynamics' body FRD wrench.
pub fn wrench_frd(msg: &WrenchStamped) -> na::Vector6<f64> {
    let f = frames::swap_flu_frd(&na::Vector3::new(
        msg.wrench.force.x,
        msg.wrench.force.y,
        msg.wrench.force.z,
    ));
    let m = frames::swap_flu_frd(&na::Vector3::new(
        msg.wrench.torque.x,
        msg.wrench.torque.y,
        msg.wrench.torque.z,
    ));
    na::Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}
