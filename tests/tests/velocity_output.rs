//! policy_node's body-velocity output asks, at full command, for the velocities the
//! Girona 500 reaches at full thrust (girona_sim's dynamics of vehicles/girona500.yaml,
//! still water): the defaults of `auv_policy::velocity_request::VelocitySettings`.

use auv_policy::velocity_request::VelocitySettings;
use auv_sim::{Command, Scenario, Simulator};

/// The body velocity (FRD: u, v, w, p, q, r) after 40 s of constant `setpoints`.
fn steady(setpoints: [f64; 5]) -> [f64; 6] {
    let path = auv_tests::harness::repo_root().join("scenarios/maze_simple.yaml");
    let mut scenario = Scenario::load(&path).unwrap();
    scenario.spec.episode.timeout_s = 1000.0;
    let mut sim = Simulator::new(scenario, 1).unwrap().0;
    for _ in 0..400 {
        sim.step(Command::Setpoints(&setpoints)).unwrap();
    }
    sim.state().velocity.into()
}

#[test]
fn the_full_command_speeds_are_the_girona_500s_at_full_thrust() {
    let v = VelocitySettings::default();
    let surge = steady([1.0, 1.0, 0.0, 0.0, 0.0])[0];
    // Port back, starboard ahead: a turn to port, negative yaw rate in FRD.
    let yaw = -steady([-1.0, 1.0, 0.0, 0.0, 0.0])[5];
    eprintln!("full thrust: surge {surge:.3} m/s, yaw rate {yaw:.3} rad/s");
    assert!((surge - v.full_surge_m_s).abs() < 0.01, "surge {surge} m/s");
    assert!(
        (yaw - v.full_yaw_rate_rad_s).abs() < 0.01,
        "yaw rate {yaw} rad/s"
    );
}
