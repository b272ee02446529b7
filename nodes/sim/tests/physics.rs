//! Physics checks against analytic values: terminal speeds from thrust and damping,
//! rest, restoring moments, RK4's order, and the frames at the ROS boundary.

use auv_sim::dynamics::{Dynamics, State};
use auv_sim::thrusters::ThrusterBank;
use auv_sim::vehicle::{Vehicle, VehicleSpec};
use auv_sim::{Command, Scenario, Simulator};
use nalgebra::{UnitQuaternion, Vector3};
use std::path::PathBuf;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn spec(file: &str) -> VehicleSpec {
    let text = std::fs::read_to_string(repo(file)).unwrap();
    serde_yaml_ng::from_str(&text).unwrap()
}

fn girona() -> Vehicle {
    Vehicle::load(&repo("vehicles/girona500.yaml")).unwrap()
}

/// Integrates `seconds` with setpoints held, RK4 step `h`, no current.
fn run(vehicle: &Vehicle, state: State, setpoints: &[f64], seconds: f64, h: f64) -> State {
    let dynamics = Dynamics::new(vehicle.clone());
    let mut bank = ThrusterBank::new(&vehicle.thrusters);
    bank.command(setpoints);
    let mut s = state;
    let steps = (seconds / h).round() as usize;
    for _ in 0..steps {
        let tau = bank.step_wrenches(h);
        s = dynamics.rk4_step(&s, &tau, &Vector3::zeros(), h);
    }
    s
}

/// Full thrust of one UWSim thruster: 6.835e-5 * 1500^2 N.
const FULL_THRUST_N: f64 = 6.835e-5 * 1500.0 * 1500.0;

#[test]
fn terminal_surge_speed_matches_thrust_over_quadratic_damping() {
    let s = run(
        &girona(),
        State::at_rest(Vector3::zeros(), 0.0),
        &[1.0, 1.0, 0.0, 0.0, 0.0],
        60.0,
        0.01,
    );
    let analytic = (2.0 * FULL_THRUST_N / 148.0).sqrt();
    let u = s.velocity[0];
    assert!(
        (u - analytic).abs() < 1e-6 * analytic,
        "u = {u}, analytic {analytic}"
    );
    assert!(u > 1.44 && u < 1.45, "{u}");
    // Straight ahead: no sway, no yaw.
    assert!(s.velocity[1].abs() < 1e-9 && s.velocity[5].abs() < 1e-9);
}

#[test]
fn terminal_yaw_rate_under_opposed_surge_thrust() {
    let s = run(
        &girona(),
        State::at_rest(Vector3::zeros(), 0.0),
        &[1.0, -1.0, 0.0, 0.0, 0.0],
        60.0,
        0.01,
    );
    // 130 r + 180 r^2 = 2 * 0.4 m * F.
    let moment = 2.0 * 0.4 * FULL_THRUST_N;
    let analytic = (-130.0 + (130.0f64.powi(2) + 4.0 * 180.0 * moment).sqrt()) / (2.0 * 180.0);
    let r = s.velocity[5];
    assert!(
        (r - analytic).abs() < 1e-6 * analytic,
        "r = {r}, analytic {analytic}"
    );
    // Port forward, starboard astern turns to starboard: positive FRD yaw rate.
    assert!(r > 0.5);
    // Pure rotation in the plane (the vehicle only sinks slowly, see below).
    assert!(
        s.velocity[0].abs() < 1e-9 && s.velocity[1].abs() < 1e-9,
        "{}",
        s.velocity
    );
}

#[test]
fn stonefish_placement_gives_its_own_yaw_arm() {
    let v = Vehicle::load(&repo("vehicles/girona500_stonefish.yaml")).unwrap();
    let bank = ThrusterBank::new(&v.thrusters);
    let b = bank.allocation();
    assert!((b[(5, 0)] - 0.26).abs() < 1e-12 && (b[(5, 1)] + 0.26).abs() < 1e-12);
    assert!((b[(4, 2)] + 0.53).abs() < 1e-12 && (b[(4, 3)] - 0.58).abs() < 1e-12);
    // Positive surge setpoints move this vehicle forward too.
    let s = run(
        &v,
        State::at_rest(Vector3::zeros(), 0.0),
        &[1.0, 1.0, 0.0, 0.0, 0.0],
        20.0,
        0.01,
    );
    assert!(s.velocity[0] > 1.4 && s.position_ned_m.x > 20.0);
}

#[test]
fn a_neutral_vehicle_at_rest_stays_at_rest() {
    let mut spec = spec("vehicles/girona500.yaml");
    spec.buoyancy.sphere_radius_m = None;
    spec.buoyancy.volume_m3 = Some(spec.mass_kg / spec.buoyancy.water_density_kg_m3);
    let v = Vehicle::from_spec(spec).unwrap();
    let start = State::at_rest(Vector3::new(3.0, -2.0, 5.0), 0.7);
    let s = run(&v, start, &[0.0; 5], 120.0, 0.01);
    assert!((s.position_ned_m - start.position_ned_m).norm() < 1e-12);
    assert!(s.velocity.norm() < 1e-12);
    assert!(s.attitude.angle_to(&start.attitude) < 1e-12);
}

#[test]
fn uwsim_buoyancy_sinks_at_the_rate_its_net_weight_gives() {
    let v = girona();
    let net_n = v.weight_n - v.buoyancy_n;
    assert!(net_n > 0.0 && net_n < 0.2, "{net_n}");
    // m_total w' = W - B - D_q w^2 from rest: w(t) = w_t tanh(D_q w_t t / m_total).
    let terminal = (net_n / 148.0).sqrt();
    let m_total = v.mass_kg + 49.0;
    for t in [10.0, 60.0, 120.0] {
        let s = run(
            &v,
            State::at_rest(Vector3::zeros(), 0.0),
            &[0.0; 5],
            t,
            0.01,
        );
        let analytic = terminal * (148.0 * terminal * t / m_total).tanh();
        let w = s.velocity[2];
        assert!(
            (w - analytic).abs() < 1e-6 * analytic,
            "t {t}: w {w} vs {analytic}"
        );
        assert!(s.attitude.angle() < 1e-9, "sinks level");
    }
}

#[test]
fn roll_and_pitch_disturbances_decay() {
    let v = girona();
    let tilted = State {
        attitude: UnitQuaternion::from_euler_angles(0.4, -0.3, 1.0),
        ..State::at_rest(Vector3::zeros(), 0.0)
    };
    let mut peak = f64::INFINITY;
    let mut s = tilted;
    for _ in 0..6 {
        s = run(&v, s, &[0.0; 5], 5.0, 0.01);
        let (roll, pitch, _) = s.attitude.euler_angles();
        let tilt = roll.abs().max(pitch.abs());
        assert!(tilt < peak, "tilt {tilt} did not shrink from {peak}");
        peak = tilt;
    }
    assert!(peak < 1e-3, "still tilted by {peak} rad after 30 s");
}

/// State after a 5 s manoeuvre (setpoints change every 0.1 s control period, current
/// on). The setpoints keep their sign: thrust c |n| n has a kink where a propeller
/// reverses.
fn manoeuvre(v: &Vehicle, h: f64) -> State {
    let dynamics = Dynamics::new(v.clone());
    let mut bank = ThrusterBank::new(&v.thrusters);
    let mut s = State::at_rest(Vector3::zeros(), 0.0);
    let substeps = (0.1 / h).round() as usize;
    for k in 0..50 {
        let t = k as f64 * 0.1;
        bank.command(&[
            0.6 + 0.4 * (0.9 * t).sin(),
            0.5 + 0.4 * (0.7 * t).cos(),
            0.3 + 0.2 * (1.3 * t).sin(),
            -0.4,
            0.3 + 0.2 * (0.5 * t).sin(),
        ]);
        for _ in 0..substeps {
            let tau = bank.step_wrenches(h);
            s = dynamics.rk4_step(&s, &tau, &Vector3::new(0.2, -0.1, 0.0), h);
        }
    }
    s
}

fn error(a: &State, b: &State) -> f64 {
    (a.position_ned_m - b.position_ned_m).norm()
        + (a.velocity - b.velocity).norm()
        + a.attitude.angle_to(&b.attitude)
}

/// Observed orders of convergence at h = 50, 25, 12.5 ms against h = 0.3125 ms.
fn orders(v: &Vehicle) -> Vec<f64> {
    let reference = manoeuvre(v, 0.1 / 320.0);
    let errors: Vec<f64> = [0.05, 0.025, 0.0125]
        .iter()
        .map(|&h| error(&manoeuvre(v, h), &reference))
        .collect();
    eprintln!("{}: RK4 errors at h = 50, 25, 12.5 ms: {errors:?}", v.name);
    errors.windows(2).map(|p| (p[0] / p[1]).log2()).collect()
}

#[test]
fn rk4_converges_at_fourth_order_on_smooth_dynamics() {
    // Quadratic damping d |v| v is only C1 where a velocity crosses zero; with linear
    // damping instead the model is smooth and RK4 must show its full order (Coriolis,
    // restoring, current, quaternion kinematics and in-step thrust all included).
    let mut spec = spec("vehicles/girona500.yaml");
    spec.linear_damping = [60.0, 80.0, 80.0, 130.0, 130.0, 130.0];
    spec.quadratic_damping = [0.0; 6];
    let orders = orders(&Vehicle::from_spec(spec).unwrap());
    for order in &orders {
        assert!((3.85..4.15).contains(order), "orders {orders:?}");
    }
}

#[test]
fn rk4_keeps_about_fourth_order_on_the_girona500() {
    // With |v| v damping each zero crossing of a velocity adds an O(h^3) local error,
    // so the observed order drifts below 4 as h shrinks, but stays well above 3.
    let orders = orders(&girona());
    for order in &orders {
        assert!((3.4..4.4).contains(order), "orders {orders:?}");
    }
}

#[test]
fn default_10_ms_step_is_within_a_millimetre_of_a_1_ms_reference() {
    let v = girona();
    let e = (manoeuvre(&v, 0.01).position_ned_m - manoeuvre(&v, 0.001).position_ned_m).norm();
    eprintln!("10 ms vs 1 ms after a 5 s manoeuvre: {e:.3e} m");
    assert!(e < 1e-3, "{e}");
}

/// A simulator of `world` whose navigation sensors read the exact state: these
/// tests check the physics at the ROS boundary (noise has its own tests).
fn simulator(world: &str) -> Simulator {
    let mut scenario = Scenario::load(&repo(world)).unwrap();
    scenario.spec.navigation_noise = auv_sim::navigation::NavigationNoise::Ideal;
    Simulator::new(scenario, 1).unwrap().0
}

#[test]
fn ros_boundary_frames_follow_a_known_motion() {
    use auv_sim::ros::{Frames, dvl, imu, odometry};
    let mut sim = simulator("scenarios/open_water.yaml");
    let frames = Frames::for_robot("girona500");
    let start = odometry(&sim, &frames);
    let p0 = start.pose.pose.position;
    // Heading along +x (east) in this scenario: surge moves the vehicle east.
    for _ in 0..50 {
        sim.step(Command::Setpoints(&[1.0, 1.0, 0.0, 0.0, 0.0]))
            .unwrap();
    }
    let odom = odometry(&sim, &frames);
    let p = &odom.pose.pose.position;
    assert!(p.x - p0.x > 3.0, "moved east: {p:?} from {p0:?}");
    assert!((p.y - p0.y).abs() < 1e-6);
    assert!(p.z < 0.0, "below the surface is negative z in ENU");
    assert_eq!(odom.child_frame_id, "girona500/base_link");
    assert_eq!(odom.header.frame_id, "world");
    let twist = dvl(&sim, &frames).twist;
    assert!(twist.linear.x > 0.5, "forward is +x in FLU");
    // Sway to starboard is -y in FLU; turning to starboard is a negative ENU yaw rate.
    for _ in 0..30 {
        sim.step(Command::Setpoints(&[1.0, -1.0, 0.0, 0.0, 1.0]))
            .unwrap();
    }
    let twist = dvl(&sim, &frames).twist;
    assert!(twist.linear.y < -0.1, "{:?}", twist.linear);
    assert!(twist.angular.z < -0.3, "{:?}", twist.angular);
    let imu = imu(&sim, &frames);
    assert_eq!(imu.angular_velocity.z, twist.angular.z);
    // Yaw from the odometry quaternion decreased (clockwise seen from above).
    let q = odometry(&sim, &frames).pose.pose.orientation;
    let yaw = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
        .euler_angles()
        .2;
    assert!(yaw < -0.5, "{yaw}");
}

#[test]
fn accelerometer_reads_plus_g_at_rest() {
    let sim = simulator("scenarios/open_water.yaml");
    let a = auv_sim::ros::imu(&sim, &auv_sim::ros::Frames::for_robot("g")).linear_acceleration;
    assert!(a.x.abs() < 1e-2 && a.y.abs() < 1e-2, "{a:?}");
    assert!((a.z - 9.81).abs() < 0.01, "{a:?}");
}

#[test]
fn every_shipped_scenario_loads_and_runs() {
    let dir = repo("scenarios");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "yaml") {
            let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let (mut sim, reset) = Simulator::new(scenario, 5).unwrap();
            assert_eq!(reset.kind, auv_sim::EventKind::Reset);
            for _ in 0..20 {
                sim.step(Command::Setpoints(&[0.3, 0.3, 0.0, 0.0, 0.0]))
                    .unwrap();
            }
            count += 1;
        }
    }
    assert!(count >= 7, "{count} scenarios");
}

/// `start.depth_jitter_m` moves each episode's depth, and the depth hold holds the
/// episode's depth, not the scenario's: the survey flies at another altitude.
#[test]
fn a_jittered_start_depth_is_the_depth_the_hold_keeps() {
    let mut scenario = Scenario::load(&repo("scenarios/pipeline_straight.yaml")).unwrap();
    let nominal = scenario.spec.start.depth_m;
    scenario.spec.start.depth_jitter_m = 1.0;
    let mut depths = Vec::new();
    for seed in 0..6 {
        let (mut sim, _) = Simulator::new(scenario.clone(), seed).unwrap();
        let start = -sim.position_enu().z;
        assert!((start - nominal).abs() <= 1.0, "seed {seed}: {start} m");
        for _ in 0..300 {
            sim.step(Command::Setpoints(&[0.5, 0.5, 0.0, 0.0, 0.0]))
                .unwrap();
        }
        let held = -sim.position_enu().z;
        assert!(
            (held - start).abs() < 0.05,
            "seed {seed}: {start} m, then {held} m"
        );
        depths.push(start);
    }
    let spread = depths.iter().copied().fold(f64::MIN, f64::max)
        - depths.iter().copied().fold(f64::MAX, f64::min);
    assert!(spread > 0.5, "{depths:?}");
    scenario.spec.start.depth_jitter_m = -1.0;
    let refused = Scenario::new(scenario.spec.clone(), scenario.vehicle.clone());
    assert!(refused.is_err_and(|e| e.to_string().contains("jitters >= 0")));
}
