//! girona_sim's stand-in for COLA2's body-velocity controller
//! (`controller/body_velocity_req`): per enabled axis, the damping force of the
//! requested velocity and the Coriolis force of the measured one (feed-forward from
//! the vehicle model, so a reachable request is held without a steady error in still
//! water; a current leaves one, as there is no integral term) plus a proportional
//! term that closes the gap in about `TIME_CONSTANT_S`;
//! the body wrench of the enabled axes is then allocated to the thrusters by least
//! squares and each thrust turned into the setpoint that makes it. Disabled axes get
//! no force, as COLA2 leaves them to other requests (or to nobody). It measures the
//! true body velocity (a perfect navigator), and it is not COLA2's tuned PID.

use crate::dynamics;
use crate::thrusters::ThrusterBank;
use crate::vehicle::Vehicle;
use auv_msgs::cola2_msgs::BodyVelocityReq;
use nalgebra::{DMatrix, DVector, Vector6};

/// Time in which the proportional term alone would close a velocity error, s.
pub const TIME_CONSTANT_S: f64 = 1.0;

/// A body-velocity request: FRD, m/s and rad/s, and which axes it controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityRequest {
    pub velocity_frd: Vector6<f64>,
    pub enabled: [bool; 6],
}

impl VelocityRequest {
    /// From COLA2's message (whose axes are FRD, as its navigator's body velocity is).
    pub fn from_msg(m: &BodyVelocityReq) -> VelocityRequest {
        let (l, a, d) = (&m.twist.linear, &m.twist.angular, &m.disable_axis);
        VelocityRequest {
            velocity_frd: Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z),
            enabled: [!d.x, !d.y, !d.z, !d.roll, !d.pitch, !d.yaw],
        }
    }

    /// Why it cannot be flown, if it cannot: a non-finite velocity on an enabled axis.
    pub fn invalid(&self) -> Option<String> {
        const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
        (0..6)
            .find(|&i| self.enabled[i] && !self.velocity_frd[i].is_finite())
            .map(|i| format!("velocity on axis {} is {}", AXES[i], self.velocity_frd[i]))
    }
}

/// The body wrench (FRD, N and N m) that `request` asks for at body velocity
/// `velocity_frd`: zero on disabled axes.
pub fn wrench(
    vehicle: &Vehicle,
    request: &VelocityRequest,
    velocity_frd: &Vector6<f64>,
) -> Vector6<f64> {
    let mass = vehicle.m_rb + vehicle.m_a;
    let coriolis = dynamics::coriolis(&vehicle.m_rb, velocity_frd)
        + dynamics::coriolis(&vehicle.m_a, velocity_frd);
    Vector6::from_fn(|i, _| {
        if !request.enabled[i] {
            return 0.0;
        }
        let v = request.velocity_frd[i];
        let feed_forward = vehicle.d_lin[i] * v + vehicle.d_quad[i] * v.abs() * v + coriolis[i];
        feed_forward + mass[(i, i)] / TIME_CONSTANT_S * (v - velocity_frd[i])
    })
}

/// The thruster setpoints (in [-1, 1]) whose steady thrusts come nearest, by least
/// squares over the enabled axes, to `wrench`.
pub fn setpoints(
    thrusters: &ThrusterBank,
    request: &VelocityRequest,
    wrench: &Vector6<f64>,
) -> Vec<f64> {
    let rows: Vec<usize> = (0..6).filter(|&i| request.enabled[i]).collect();
    let n = thrusters.len();
    if rows.is_empty() {
        return vec![0.0; n];
    }
    let b = thrusters.allocation();
    let a = DMatrix::from_fn(rows.len(), n, |r, c| b[(rows[r], c)]);
    let tau = DVector::from_fn(rows.len(), |r, _| wrench[rows[r]]);
    let thrust = a
        .svd(true, true)
        .solve(&tau, 1e-9)
        .unwrap_or_else(|_| DVector::zeros(n));
    thrusters
        .specs()
        .iter()
        .zip(thrust.iter())
        .map(|(spec, &f)| {
            // Thrust = coefficient * |n| * n, n = gain * setpoint.
            let speed = f.signum() * (f.abs() / spec.thrust_coefficient).sqrt();
            (speed / spec.setpoint_gain).clamp(-1.0, 1.0)
        })
        .collect()
}
