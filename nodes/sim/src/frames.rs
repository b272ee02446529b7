//! The one place where the dynamics' NED (world) / FRD (body) meet REP-103's ENU
//! (world) / FLU (body) used at the ROS boundary and in scenario files.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector6};

/// A world point: ENU (east, north, up) <-> NED (north, east, down). The map is its
/// own inverse.
pub fn swap_enu_ned(p: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(p.y, p.x, -p.z)
}

/// A body vector: FLU <-> FRD (the map is its own inverse).
pub fn swap_flu_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// Body velocities (linear; angular) FRD -> FLU.
pub fn twist_frd_to_flu(nu: &Vector6<f64>) -> Vector6<f64> {
    Vector6::new(nu[0], -nu[1], -nu[2], nu[3], -nu[4], -nu[5])
}

/// Rotation taking NED coordinates to ENU coordinates.
fn enu_from_ned() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Rotation taking FLU coordinates to FRD coordinates (half a turn about x).
fn frd_from_flu() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// Attitude FRD -> NED to attitude FLU -> ENU (what REP-103 consumers expect).
pub fn attitude_ned_to_enu(q_ned_frd: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    enu_from_ned() * q_ned_frd * frd_from_flu()
}

/// Attitude FLU -> ENU to attitude FRD -> NED (the inverse of [`attitude_ned_to_enu`]).
pub fn attitude_enu_to_ned(q_enu_flu: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    enu_from_ned().inverse() * q_enu_flu * frd_from_flu().inverse()
}

/// Heading about the vertical: ENU yaw (counter-clockwise from east) <-> NED yaw
/// (clockwise from north). The map is its own inverse.
pub fn swap_heading(yaw_rad: f64) -> f64 {
    wrap_angle(std::f64::consts::FRAC_PI_2 - yaw_rad)
}

/// An angle in (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor();
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// ENU yaw of an FLU -> ENU attitude.
pub fn yaw_of(q: &UnitQuaternion<f64>) -> f64 {
    q.euler_angles().2
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn heading_north_is_enu_yaw_half_pi() {
        let q = attitude_ned_to_enu(&UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0));
        assert!((yaw_of(&q) - FRAC_PI_2).abs() < 1e-12);
        // Body forward (x) points north (ENU +y); body left points west.
        let fwd = q.transform_vector(&Vector3::x());
        let left = q.transform_vector(&Vector3::y());
        assert!((fwd - Vector3::y()).norm() < 1e-12, "{fwd}");
        assert!((left + Vector3::x()).norm() < 1e-12, "{left}");
    }

    #[test]
    fn attitude_conversion_agrees_with_vector_conversion() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let q_enu = attitude_ned_to_enu(&q);
        let v_flu = Vector3::new(0.4, -1.3, 2.0);
        let via_ned = swap_enu_ned(&q.transform_vector(&swap_flu_frd(&v_flu)));
        assert!((q_enu.transform_vector(&v_flu) - via_ned).norm() < 1e-12);
    }

    #[test]
    fn heading_swap_and_wrap() {
        assert!((swap_heading(0.0) - FRAC_PI_2).abs() < 1e-12);
        assert!((swap_heading(FRAC_PI_2)).abs() < 1e-12);
        assert!((swap_heading(swap_heading(2.5)) - 2.5).abs() < 1e-12);
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
