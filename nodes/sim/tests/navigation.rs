//! The navigation sensors' statistics, measured from what girona_sim publishes (its
//! core's DVL, IMU and pressure messages, against the ground-truth odometry of the
//! same state), match the models in vehicles/girona500.yaml within sampling error;
//! `navigation_noise: ideal` publishes the truth exactly. The COLA2 interface's
//! navigator reads the same streams.

use auv_msgs::geometry_msgs::Quaternion;
use auv_sim::core::{Interface, Mode, Output, Settings, SimCore, State};
use auv_sim::navigation::NavigationNoise;
use auv_sim::navigator::LatLon;
use auv_sim::ros::Frames;
use auv_sim::{Scenario, Simulator};
use std::path::PathBuf;
use std::time::Instant;

fn scenario(noise: NavigationNoise) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/maze_simple.yaml");
    let mut s = Scenario::load(&path).unwrap();
    s.spec.episode.timeout_s = 20.0;
    s.spec.navigation_noise = noise;
    s
}

/// The states of `episodes` episodes flown ahead at 60 % thrust, by episode.
fn episodes(noise: NavigationNoise, episodes: u64) -> Vec<Vec<State>> {
    episodes_on(noise, episodes, Interface::Native)
}

/// The same, with girona_sim standing in for `interface`.
fn episodes_on(noise: NavigationNoise, episodes: u64, interface: Interface) -> Vec<Vec<State>> {
    let settings = Settings {
        mode: Mode::Fast,
        interface,
        seed: 11,
        setpoint_timeout_ns: u64::MAX,
        auto_reset: true,
        max_episodes: episodes,
        command_topic: "thrusters/setpoints".to_owned(),
    };
    let (sim, reset) = Simulator::new(scenario(noise), settings.seed).unwrap();
    let t0 = Instant::now();
    let mut core = SimCore::new(sim, &reset, Frames::for_robot("girona500"), settings, t0);
    let forward = auv_msgs::setpoints::Setpoints {
        stamp: None,
        values: vec![0.6, 0.6, 0.0, 0.0, 0.0],
    }
    .to_msg();
    let mut by_episode: Vec<Vec<State>> = Vec::new();
    loop {
        // A new episode forgets the last one's command.
        core.on_command(auv_sim::core::Received::setpoints(&forward));
        for o in core.poll(t0).unwrap() {
            match o {
                Output::Event(e) if e.kind == auv_msgs::auv::EpisodeEvent::RESET => {
                    by_episode.push(Vec::new())
                }
                Output::State(s) => by_episode.last_mut().unwrap().push(*s),
                Output::Stop => return by_episode,
                _ => {}
            }
        }
    }
}

fn yaw(q: &Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Least squares `y = a + b x`: (a, b, residual std).
fn fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let r: Vec<f64> = x.iter().zip(y).map(|(u, v)| v - a - b * u).collect();
    (a, b, std(&r))
}

fn near(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got - want).abs() <= rel * want,
        "{what}: measured {got:.6}, vehicle file {want:.6} (tolerance {:.0} %)",
        rel * 100.0
    );
}

#[test]
fn the_published_navigation_streams_have_the_vehicle_files_statistics() {
    let runs = episodes(NavigationNoise::Vehicle, 60);
    let nav = &scenario(NavigationNoise::Vehicle).navigation;
    let (dvl, ahrs, pressure) = (
        nav.dvl.as_ref().unwrap(),
        nav.ahrs.as_ref().unwrap(),
        nav.pressure.as_ref().unwrap(),
    );
    let (mut scales, mut biases, mut dvl_noise) = (vec![], vec![], vec![]);
    let (mut heading_bias, mut heading_noise, mut gyro_noise) = (vec![], vec![], vec![]);
    let (mut pressure_err, mut pings, mut lost, mut readings) = (vec![], 0usize, 0usize, 0usize);
    for states in &runs {
        let (mut v, mut err, mut h, mut g) = (vec![], vec![], vec![], vec![]);
        for s in states {
            let truth = &s.odometry.twist.twist;
            pings += 1;
            match s.dvl.twist.linear.x {
                x if x.is_nan() => lost += 1,
                x => {
                    v.push(truth.linear.x);
                    err.push(x - truth.linear.x);
                }
            }
            h.push(wrap(
                yaw(&s.imu.orientation) - yaw(&s.odometry.pose.pose.orientation),
            ));
            g.push(s.imu.angular_velocity.z - truth.angular.z);
            if let Some(p) = &s.pressure {
                readings += 1;
                let depth = -s.odometry.pose.pose.position.z;
                pressure_err.push(p.fluid_pressure - pressure.pressure_at(depth, 9.81));
                assert_eq!(p.variance, pressure.noise_std_pa.powi(2));
            }
            let cov = &s.imu.orientation_covariance;
            assert_eq!(cov[8], ahrs.orientation_variance()[2], "heading variance");
        }
        assert!(v.len() > 50, "{} valid pings in an episode", v.len());
        let (a, b, r) = fit(&v, &err);
        biases.push(a);
        scales.push(b);
        dvl_noise.push(r);
        heading_bias.push(mean(&h));
        heading_noise.push(std(&h));
        gyro_noise.push(std(&g));
    }
    // Per-episode draws: spread across episodes (60 draws: about 10 % standard error).
    near(
        "DVL scale factor std",
        std(&scales),
        dvl.scale_factor_std,
        0.35,
    );
    near("DVL bias std", std(&biases), dvl.bias_std_m_s, 0.35);
    near(
        "heading bias std, deg",
        std(&heading_bias).to_degrees(),
        ahrs.heading_bias_std_deg,
        0.35,
    );
    // White noise within an episode (thousands of samples).
    near("DVL noise std", mean(&dvl_noise), dvl.noise_std_m_s, 0.1);
    near(
        "heading noise std, deg",
        mean(&heading_noise).to_degrees(),
        ahrs.heading_noise_std_deg,
        0.15,
    );
    near(
        "gyro noise std, deg/s",
        mean(&gyro_noise).to_degrees(),
        ahrs.gyro_noise_std_deg_s,
        0.15,
    );
    near(
        "pressure noise std",
        std(&pressure_err),
        pressure.noise_std_pa,
        0.1,
    );
    assert!(mean(&pressure_err).abs() < 10.0, "pressure is unbiased");
    // Rates: one DVL ping and one AHRS sample per 10 Hz state, pressure at 10 Hz.
    assert_eq!(readings, pings, "pressure readings at the control rate");
    // Bottom-lock loss: a two-state chain, lost in p / (p + period / mean) of pings.
    let q = 0.1 / dvl.dropout_mean_s;
    let want = dvl.dropout_probability / (dvl.dropout_probability + q);
    near(
        "DVL dropout fraction",
        lost as f64 / pings as f64,
        want,
        0.4,
    );
}

#[test]
fn ideal_navigation_publishes_the_truth() {
    for states in episodes(NavigationNoise::Ideal, 2) {
        for s in states {
            assert_eq!(s.dvl.twist, s.odometry.twist.twist);
            assert_eq!(s.imu.orientation, s.odometry.pose.pose.orientation);
            assert_eq!(s.imu.orientation_covariance, [0.0; 9]);
        }
    }
}

const ORIGIN: LatLon = LatLon {
    latitude_deg: 41.7781,
    longitude_deg: 3.0326,
};

fn angle_between(a: &Quaternion, b: &Quaternion) -> f64 {
    let dot = (a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w)
        .abs()
        .min(1.0);
    2.0 * dot.acos()
}

#[test]
fn cola2_navigation_carries_the_native_streams_in_cola2_frames() {
    let cola2 = Interface::Cola2 { origin: ORIGIN };
    for noise in [NavigationNoise::Ideal, NavigationNoise::Vehicle] {
        let mut worst_drift_m: f64 = 0.0;
        for states in episodes_on(noise, 3, cola2) {
            for s in &states {
                let nav = s.nav_sts.as_ref().expect("NavSts with every state");
                assert_eq!(nav.header.stamp, s.dvl.header.stamp);
                let twist = nav.twist_flu();
                let dvl = &s.dvl.twist;
                if dvl.linear.x.is_nan() {
                    // A lost ping is held: NavSts keeps the last velocity for a while.
                    continue;
                }
                assert_eq!(twist.twist.linear, dvl.linear, "{noise:?}");
                let rate_error = (twist.twist.angular.z - dvl.angular.z).abs();
                assert!(rate_error < 1e-6, "yaw rate off by {rate_error} rad/s");
                let imu = nav.imu_enu();
                let off = angle_between(&imu.orientation, &s.imu.orientation);
                assert!(off < 1e-6, "{noise:?}: orientation off by {off} rad");
                let p = &s.odometry.pose.pose.position;
                let (north, east) = (nav.position.north - p.y, nav.position.east - p.x);
                worst_drift_m = worst_drift_m.max(north.hypot(east));
                let geo = ORIGIN.offset(nav.position.north, nav.position.east);
                assert_eq!(nav.global_position.latitude, geo.latitude_deg);
                assert_eq!(nav.origin.longitude, ORIGIN.longitude_deg);
            }
        }
        match noise {
            // Trapezoids over exact velocities: millimetres in 20 s.
            NavigationNoise::Ideal => assert!(worst_drift_m < 0.01, "{worst_drift_m} m"),
            // The noisy DVL's scale and bias errors: decimetres, not metres, in 20 s.
            NavigationNoise::Vehicle => {
                assert!(
                    worst_drift_m > 0.001 && worst_drift_m < 1.0,
                    "{worst_drift_m} m"
                )
            }
        }
    }
}
