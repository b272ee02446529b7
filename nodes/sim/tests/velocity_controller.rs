//! girona_sim's body-velocity controller (COLA2's controller/body_velocity_req) on
//! the Girona 500 of the default maze, stepped in-process: it reaches and holds a
//! surge and a yaw rate request, leaves disabled axes without force, and refuses a
//! request it cannot fly.

use auv_msgs::cola2_msgs::{BodyVelocityReq, Bool6Axis};
use auv_sim::velocity_controller::{self, VelocityRequest};
use auv_sim::{Command, Scenario, Simulator};
use std::path::PathBuf;

fn simulator() -> Simulator {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/maze_simple.yaml");
    let mut s = Scenario::load(&path).unwrap();
    s.spec.episode.timeout_s = 1000.0;
    Simulator::new(s, 7).unwrap().0
}

/// Surge and yaw only, as policy_node's obstacle models ask.
fn request(surge_m_s: f64, yaw_rate_rad_s: f64) -> VelocityRequest {
    let mut m = BodyVelocityReq {
        disable_axis: Bool6Axis {
            x: false,
            y: true,
            z: true,
            roll: true,
            pitch: true,
            yaw: false,
        },
        ..BodyVelocityReq::default()
    };
    m.twist.linear.x = surge_m_s;
    m.twist.angular.z = yaw_rate_rad_s;
    VelocityRequest::from_msg(&m)
}

/// Flies `r` for `seconds`; the body velocity at the end (FRD).
fn fly(sim: &mut Simulator, r: &VelocityRequest, seconds: f64) -> nalgebra::Vector6<f64> {
    let steps = (seconds / 0.1).round() as usize;
    for _ in 0..steps {
        let wrench = velocity_controller::wrench(sim.vehicle(), r, &sim.state().velocity);
        let setpoints = velocity_controller::setpoints(sim.thrusters(), r, &wrench);
        assert!(setpoints.iter().all(|s| (-1.0..=1.0).contains(s)));
        sim.step(Command::Setpoints(&setpoints)).unwrap();
    }
    sim.state().velocity
}

#[test]
fn a_surge_request_is_reached_and_held() {
    let mut sim = simulator();
    let v = fly(&mut sim, &request(0.5, 0.0), 20.0);
    assert!((v[0] - 0.5).abs() < 0.01, "surge {} m/s", v[0]);
    assert!(v[5].abs() < 0.01, "yaw rate {} rad/s", v[5]);
}

#[test]
fn a_yaw_rate_request_is_reached_while_surging() {
    let mut sim = simulator();
    let v = fly(&mut sim, &request(0.3, 0.2), 20.0);
    assert!((v[0] - 0.3).abs() < 0.02, "surge {} m/s", v[0]);
    assert!((v[5] - 0.2).abs() < 0.01, "yaw rate {} rad/s", v[5]);
}

#[test]
fn disabled_axes_get_no_force_and_all_disabled_is_zero_thrust() {
    let sim = simulator();
    let r = request(0.5, 0.1);
    let w = velocity_controller::wrench(sim.vehicle(), &r, &sim.state().velocity);
    for axis in [1, 2, 3, 4] {
        assert_eq!(w[axis], 0.0, "axis {axis}");
    }
    let none = VelocityRequest {
        enabled: [false; 6],
        ..r
    };
    let w = velocity_controller::wrench(sim.vehicle(), &none, &sim.state().velocity);
    assert_eq!(
        velocity_controller::setpoints(sim.thrusters(), &none, &w),
        vec![0.0; 5]
    );
}

#[test]
fn a_non_finite_velocity_on_an_enabled_axis_is_refused_and_named() {
    let mut r = request(0.5, 0.0);
    r.velocity_frd[5] = f64::NAN;
    assert_eq!(r.invalid().as_deref(), Some("velocity on axis yaw is NaN"));
    r.velocity_frd[5] = 0.0;
    r.velocity_frd[2] = f64::NAN;
    assert_eq!(r.invalid(), None, "the z axis is disabled");
}
