//! Fossen's 6-DOF model, paper eq. 1: M v' + C(v) v + D(v) v + g(eta) = tau, in NED
//! (world) and FRD (body), integrated with classical RK4.
//!
//! Ocean current enters through the relative velocity v_r = v - v_c in the added-mass
//! Coriolis and damping terms (Fossen 2011, eq. 10.138), for an irrotational current
//! constant in the world frame over a step.

use crate::vehicle::Vehicle;
use auv_msgs::dispatched;
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

/// Vehicle state: pose in NED and body velocities in FRD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Body origin in the world frame (north, east, down), m.
    pub position_ned_m: Vector3<f64>,
    /// Rotation from body FRD to world NED.
    pub attitude: UnitQuaternion<f64>,
    /// Body velocities (u, v, w) m/s and (p, q, r) rad/s, FRD.
    pub velocity: Vector6<f64>,
}

impl State {
    /// At rest at `position_ned_m` with yaw `heading_ned_rad` (clockwise from north).
    pub fn at_rest(position_ned_m: Vector3<f64>, heading_ned_rad: f64) -> State {
        State {
            position_ned_m,
            attitude: UnitQuaternion::from_euler_angles(0.0, 0.0, heading_ned_rad),
            velocity: Vector6::zeros(),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.position_ned_m.iter().all(|v| v.is_finite())
            && self.attitude.coords.iter().all(|v| v.is_finite())
            && self.velocity.iter().all(|v| v.is_finite())
    }
}

/// The time derivative of a [`State`], in raw coordinates (the quaternion rate is not
/// a unit quaternion).
#[derive(Debug, Clone, Copy)]
struct Rate {
    position: Vector3<f64>,
    attitude: Quaternion<f64>,
    velocity: Vector6<f64>,
}

/// Raw state coordinates RK4 adds rates to; the quaternion is normalised at the end of
/// each step.
#[derive(Debug, Clone, Copy)]
struct Raw {
    position: Vector3<f64>,
    attitude: Quaternion<f64>,
    velocity: Vector6<f64>,
}

impl Raw {
    #[inline(always)]
    fn advanced(&self, rate: &Rate, h: f64) -> Raw {
        Raw {
            position: self.position + rate.position * h,
            attitude: self.attitude + rate.attitude * h,
            velocity: self.velocity + rate.velocity * h,
        }
    }
}

/// C(v) v for a symmetric 6x6 mass matrix M (Fossen 2011, Theorem 3.2): with the
/// momenta p = M v, C(v) v = [w x p1; v1 x p1 + w x p2].
#[inline(always)]
pub(crate) fn coriolis(m: &nalgebra::Matrix6<f64>, nu: &Vector6<f64>) -> Vector6<f64> {
    let p = m * nu;
    let (p1, p2) = (p.fixed_rows::<3>(0), p.fixed_rows::<3>(3));
    let (v, w) = (nu.fixed_rows::<3>(0), nu.fixed_rows::<3>(3));
    let lin = w.cross(&p1);
    let ang = v.cross(&p1) + w.cross(&p2);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// The equations of motion for one vehicle.
#[derive(Debug, Clone)]
pub struct Dynamics {
    vehicle: Vehicle,
}

impl Dynamics {
    pub fn new(vehicle: Vehicle) -> Dynamics {
        Dynamics { vehicle }
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Restoring forces g(eta) in the body frame for attitude `rotation` (body -> NED).
    #[inline(always)]
    pub fn restoring(&self, rotation: &UnitQuaternion<f64>) -> Vector6<f64> {
        let vh = &self.vehicle;
        let down = rotation.inverse_transform_vector(&Vector3::z());
        let f_g = down * vh.weight_n;
        let f_b = -down * vh.buoyancy_n;
        let force = f_g + f_b;
        let moment = vh.r_g.cross(&f_g) + vh.r_b.cross(&f_b);
        -Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    }

    /// Body acceleration v' for body velocity `nu`, attitude `rotation`, applied wrench
    /// `tau` (body, about the origin) and current `current_ned` (world, m/s).
    #[inline(always)]
    pub fn acceleration(
        &self,
        nu: &Vector6<f64>,
        rotation: &UnitQuaternion<f64>,
        tau: &Vector6<f64>,
        current_ned: &Vector3<f64>,
    ) -> Vector6<f64> {
        let vh = &self.vehicle;
        // Still water (what most training runs in) skips the current's terms, which
        // are then exactly zero: a quarter of the work of this function.
        let still = *current_ned == Vector3::zeros();
        let (nu_r, current_accel) = if still {
            (*nu, None)
        } else {
            let vc = rotation.inverse_transform_vector(current_ned);
            // The body-frame current turns with the body: d/dt (R^T V_c) = v_c x w.
            let vc_dot = vc.cross(&nu.fixed_rows::<3>(3));
            (
                nu - Vector6::new(vc.x, vc.y, vc.z, 0.0, 0.0, 0.0),
                Some(vh.m_a * Vector6::new(vc_dot.x, vc_dot.y, vc_dot.z, 0.0, 0.0, 0.0)),
            )
        };
        let damping = vh.d_lin.component_mul(&nu_r)
            + vh.d_quad.component_mul(&nu_r.abs().component_mul(&nu_r));
        let rhs = tau
            - coriolis(&vh.m_rb, nu)
            - coriolis(&vh.m_a, &nu_r)
            - damping
            - self.restoring(rotation);
        vh.m_inv * current_accel.map_or(rhs, |a| rhs + a)
    }

    #[inline(always)]
    fn rate(&self, raw: &Raw, tau: &Vector6<f64>, current_ned: &Vector3<f64>) -> Rate {
        let rotation = UnitQuaternion::new_normalize(raw.attitude);
        let v = raw.velocity.fixed_rows::<3>(0).into_owned();
        let w = raw.velocity.fixed_rows::<3>(3);
        Rate {
            position: rotation.transform_vector(&v),
            attitude: raw.attitude * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5,
            velocity: self.acceleration(&raw.velocity, &rotation, tau, current_ned),
        }
    }

    /// One RK4 step of `h` seconds with the wrench at the start, middle and end of the
    /// step (from [`crate::thrusters::ThrusterBank::step_wrenches`] plus any external
    /// wrench).
    pub fn rk4_step(
        &self,
        state: &State,
        tau: &[Vector6<f64>; 3],
        current_ned: &Vector3<f64>,
        h: f64,
    ) -> State {
        rk4(self, state, tau, current_ned, h)
    }
}

dispatched! {
    /// One RK4 step at the CPU's full vector width (see [`auv_msgs::simd`]).
    fn rk4(d: &Dynamics, state: &State, tau: &[Vector6<f64>; 3], current_ned: &Vector3<f64>, h: f64) -> State => rk4_kernel
}

#[inline(always)]
fn rk4_kernel(
    d: &Dynamics,
    state: &State,
    tau: &[Vector6<f64>; 3],
    current_ned: &Vector3<f64>,
    h: f64,
) -> State {
    let y = Raw {
        position: state.position_ned_m,
        attitude: *state.attitude.quaternion(),
        velocity: state.velocity,
    };
    let k1 = d.rate(&y, &tau[0], current_ned);
    let k2 = d.rate(&y.advanced(&k1, h / 2.0), &tau[1], current_ned);
    let k3 = d.rate(&y.advanced(&k2, h / 2.0), &tau[1], current_ned);
    let k4 = d.rate(&y.advanced(&k3, h), &tau[2], current_ned);
    let sum = |f: fn(&Rate) -> Quaternion<f64>| {
        (f(&k1) + f(&k2) * 2.0 + f(&k3) * 2.0 + f(&k4)) * (h / 6.0)
    };
    State {
        position_ned_m: y.position
            + (k1.position + k2.position * 2.0 + k3.position * 2.0 + k4.position) * (h / 6.0),
        attitude: UnitQuaternion::new_normalize(y.attitude + sum(|k| k.attitude)),
        velocity: y.velocity
            + (k1.velocity + k2.velocity * 2.0 + k3.velocity * 2.0 + k4.velocity) * (h / 6.0),
    }
}
