//! An attitude and heading reference unit: orientation with white noise on roll,
//! pitch and heading and a heading bias that starts at a per-episode draw and
//! wanders (random walk), rates from gyros with white noise and a wandering bias,
//! and specific force with white noise.

use super::{check, normal};
use nalgebra::{UnitQuaternion, Vector3};
use rand_pcg::Pcg64Mcg;
use serde::Deserialize;

/// The `sensors.ahrs` section of a vehicle file; angles in degrees as datasheets
/// give them.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AhrsConfig {
    /// Outputs per second; girona_sim samples the state once per control period, so
    /// this must be the scenario's control rate.
    pub rate_hz: f64,
    /// White noise on roll and pitch, deg.
    pub attitude_noise_std_deg: f64,
    /// White noise on heading, deg.
    pub heading_noise_std_deg: f64,
    /// Heading bias at the start of an episode (magnetic disturbance, alignment), deg.
    pub heading_bias_std_deg: f64,
    /// Heading bias random walk, deg per square-root second.
    pub heading_bias_walk_deg_sqrt_s: f64,
    /// White noise on each gyro, per sample, deg/s.
    pub gyro_noise_std_deg_s: f64,
    /// Gyro bias at the start of an episode, deg/s.
    pub gyro_bias_std_deg_s: f64,
    /// Gyro bias random walk, deg/s per square-root second.
    pub gyro_bias_walk_deg_s_sqrt_s: f64,
    /// White noise on each accelerometer, m/s^2.
    pub accel_noise_std_m_s2: f64,
}

impl AhrsConfig {
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("attitude_noise_std_deg", self.attitude_noise_std_deg),
            ("heading_noise_std_deg", self.heading_noise_std_deg),
            ("heading_bias_std_deg", self.heading_bias_std_deg),
            (
                "heading_bias_walk_deg_sqrt_s",
                self.heading_bias_walk_deg_sqrt_s,
            ),
            ("gyro_noise_std_deg_s", self.gyro_noise_std_deg_s),
            ("gyro_bias_std_deg_s", self.gyro_bias_std_deg_s),
            (
                "gyro_bias_walk_deg_s_sqrt_s",
                self.gyro_bias_walk_deg_s_sqrt_s,
            ),
            ("accel_noise_std_m_s2", self.accel_noise_std_m_s2),
        ];
        check("ahrs.rate_hz", self.rate_hz, |v| v > 0.0)?;
        for (name, v) in fields {
            check(&format!("ahrs.{name}"), v, |v| v >= 0.0)?;
        }
        Ok(())
    }

    /// Orientation covariance (roll, pitch, yaw; rad^2) as a driver reports it: the
    /// white noise, plus the heading bias's spread on yaw.
    pub fn orientation_variance(&self) -> [f64; 3] {
        let att = self.attitude_noise_std_deg.to_radians().powi(2);
        let yaw = self.heading_noise_std_deg.to_radians().powi(2)
            + self.heading_bias_std_deg.to_radians().powi(2);
        [att, att, yaw]
    }

    /// Angular velocity variance per axis, (rad/s)^2: noise plus the bias's spread.
    pub fn gyro_variance(&self) -> f64 {
        self.gyro_noise_std_deg_s.to_radians().powi(2)
            + self.gyro_bias_std_deg_s.to_radians().powi(2)
    }
}

/// What the AHRS outputs at one sample. The accelerometers' error is kept apart from
/// the specific force it adds to, which only the published IMU message needs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AhrsSample {
    /// base_link (FLU) in world (ENU).
    pub orientation: UnitQuaternion<f64>,
    /// Body FLU, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Body FLU accelerometer error, m/s^2.
    pub accel_error: Vector3<f64>,
}

/// One episode's AHRS.
#[derive(Debug, Clone)]
pub struct Ahrs {
    config: AhrsConfig,
    heading_bias_rad: f64,
    gyro_bias_rad_s: Vector3<f64>,
}

impl Ahrs {
    /// This episode's starting biases, drawn from `rng`.
    pub fn new(config: AhrsConfig, rng: &mut Pcg64Mcg) -> Ahrs {
        let g = config.gyro_bias_std_deg_s.to_radians();
        Ahrs {
            heading_bias_rad: config.heading_bias_std_deg.to_radians() * normal(rng),
            gyro_bias_rad_s: Vector3::new(g * normal(rng), g * normal(rng), g * normal(rng)),
            config,
        }
    }

    pub fn config(&self) -> &AhrsConfig {
        &self.config
    }

    /// The heading bias now, rad (for tests and reports).
    pub fn heading_bias_rad(&self) -> f64 {
        self.heading_bias_rad
    }

    /// One sample of the true orientation and rates; the biases first walk over
    /// `period_s`.
    pub fn sample(&mut self, truth: &AhrsSample, period_s: f64, rng: &mut Pcg64Mcg) -> AhrsSample {
        let c = &self.config;
        let sqrt_dt = period_s.sqrt();
        self.heading_bias_rad +=
            c.heading_bias_walk_deg_sqrt_s.to_radians() * sqrt_dt * normal(rng);
        let walk = c.gyro_bias_walk_deg_s_sqrt_s.to_radians() * sqrt_dt;
        self.gyro_bias_rad_s +=
            Vector3::new(walk * normal(rng), walk * normal(rng), walk * normal(rng));
        let (roll, pitch, yaw) = truth.orientation.euler_angles();
        let att = c.attitude_noise_std_deg.to_radians();
        let orientation = UnitQuaternion::from_euler_angles(
            roll + att * normal(rng),
            pitch + att * normal(rng),
            yaw + self.heading_bias_rad + c.heading_noise_std_deg.to_radians() * normal(rng),
        );
        let g = c.gyro_noise_std_deg_s.to_radians();
        let a = c.accel_noise_std_m_s2;
        AhrsSample {
            orientation,
            angular_velocity: truth.angular_velocity
                + self.gyro_bias_rad_s
                + Vector3::new(g * normal(rng), g * normal(rng), g * normal(rng)),
            accel_error: Vector3::new(a * normal(rng), a * normal(rng), a * normal(rng)),
        }
    }
}
