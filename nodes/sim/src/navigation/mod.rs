//! The navigation sensors girona_sim publishes (DVL, AHRS, pressure depth), as a
//! vehicle has them: each modelled in its own file from the vehicle file's
//! `sensors` section, seeded per episode, and measured once per control period from
//! the true state. A scenario reads them unless it says `navigation_noise: ideal`; then,
//! or for a vehicle without a section, it reads the truth exactly. The node, the
//! trainer's environments and the evaluation all read the same [`Reading`].

mod ahrs;
mod dvl;
mod pressure;

pub use ahrs::{Ahrs, AhrsConfig, AhrsSample};
pub use dvl::{Dvl, DvlConfig};
pub use pressure::{Pressure, PressureConfig};

use crate::SimError;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

pub(crate) fn normal(rng: &mut Pcg64Mcg) -> f64 {
    StandardNormal.sample(rng)
}

pub(crate) fn check(name: &str, v: f64, ok: impl Fn(f64) -> bool) -> Result<(), String> {
    match v.is_finite() && ok(v) {
        true => Ok(()),
        false => Err(format!("sensors.{name}: {v} is out of range")),
    }
}

/// Whether a scenario's navigation sensors are noisy.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NavigationNoise {
    /// The vehicle file's sensor models (the default: what a vehicle flies on).
    #[default]
    Vehicle,
    /// The exact state, for tests that need it and for training stages before noise.
    Ideal,
}

/// The navigation sensors of a vehicle file (each absent section reads ideally).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NavigationConfig {
    pub dvl: Option<DvlConfig>,
    pub ahrs: Option<AhrsConfig>,
    pub pressure: Option<PressureConfig>,
}

fn section<T: serde::de::DeserializeOwned>(
    sensors: &serde_yaml_ng::Mapping,
    key: &str,
) -> Result<Option<T>, SimError> {
    sensors
        .get(key)
        .map(|v| serde_yaml_ng::from_value(v.clone()))
        .transpose()
        .map_err(|e| SimError::Vehicle(format!("sensors.{key}: {e}")))
}

impl NavigationConfig {
    /// The `dvl`, `ahrs` and `pressure` sections of `sensors`, validated against the
    /// scenario's control period (ns): the DVL and AHRS are sampled once per period.
    pub fn from_sensors(
        sensors: &serde_yaml_ng::Mapping,
        control_period_ns: u64,
    ) -> Result<NavigationConfig, SimError> {
        let config = NavigationConfig {
            dvl: section(sensors, "dvl")?,
            ahrs: section(sensors, "ahrs")?,
            pressure: section(sensors, "pressure")?,
        };
        let control_hz = 1e9 / control_period_ns as f64;
        let per_period = |name: &str, rate_hz: f64| {
            if (rate_hz - control_hz).abs() > 1e-6 * control_hz {
                return Err(format!(
                    "sensors.{name}.rate_hz is {rate_hz} Hz, but girona_sim samples it once \
                     per control period ({control_hz} Hz): set it to {control_hz}"
                ));
            }
            Ok(())
        };
        let checked = || -> Result<(), String> {
            if let Some(d) = &config.dvl {
                d.validate()?;
                per_period("dvl", d.rate_hz)?;
            }
            if let Some(a) = &config.ahrs {
                a.validate()?;
                per_period("ahrs", a.rate_hz)?;
            }
            if let Some(p) = &config.pressure {
                p.validate()?;
                if p.rate_hz > control_hz * (1.0 + 1e-6) {
                    return Err(format!(
                        "sensors.pressure.rate_hz is {} Hz, above the control rate {control_hz} Hz",
                        p.rate_hz
                    ));
                }
            }
            Ok(())
        };
        checked().map_err(SimError::Vehicle)?;
        Ok(config)
    }
}

/// The true state the sensors measure at one control step.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    pub time_ns: u64,
    /// Body FLU: (u, v, w) m/s.
    pub velocity: Vector3<f64>,
    /// Orientation and rates (no accelerometer error).
    pub ahrs: AhrsSample,
    /// Depth of the body origin, m (positive down).
    pub depth_m: f64,
    /// Height over the seabed, m, where the world has one.
    pub altitude_m: Option<f64>,
    pub gravity_m_s2: f64,
    pub period_s: f64,
}

/// What the navigation sensors read at one control step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reading {
    /// DVL bottom-track velocity, body FLU m/s; none without bottom lock.
    pub dvl: Option<Vector3<f64>>,
    pub ahrs: AhrsSample,
    /// Absolute pressure, Pa, when the vehicle has a pressure sensor and a reading is
    /// due.
    pub pressure_pa: Option<f64>,
}

/// One vehicle's navigation sensors over the episodes of a run.
#[derive(Debug, Clone)]
pub struct Navigation {
    config: NavigationConfig,
    noise: NavigationNoise,
    dvl: Option<Dvl>,
    ahrs: Option<Ahrs>,
    /// None for a vehicle without a pressure sensor.
    pressure: Option<Pressure>,
    rng: Pcg64Mcg,
}

impl Navigation {
    /// The sensors of `config`, noisy or ideal; each episode starts with
    /// [`Navigation::reset`].
    pub fn new(config: NavigationConfig, noise: NavigationNoise) -> Navigation {
        let pressure = config.pressure.clone().map(|p| match noise {
            NavigationNoise::Vehicle => Pressure::new(p),
            NavigationNoise::Ideal => Pressure::new(PressureConfig {
                noise_std_pa: 0.0,
                ..p
            }),
        });
        Navigation {
            config,
            noise,
            dvl: None,
            ahrs: None,
            pressure,
            rng: Pcg64Mcg::seed_from_u64(0),
        }
    }

    /// A new episode: its per-episode errors drawn from `seed`.
    pub fn reset(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
        if let Some(p) = &mut self.pressure {
            p.reset();
        }
        let noisy = self.noise == NavigationNoise::Vehicle;
        self.dvl = (self.config.dvl.clone())
            .filter(|_| noisy)
            .map(|c| Dvl::new(c, &mut self.rng));
        self.ahrs = (self.config.ahrs.clone())
            .filter(|_| noisy)
            .map(|c| Ahrs::new(c, &mut self.rng));
    }

    /// The models in use (after `navigation_noise`): none where a sensor reads ideally.
    pub fn dvl(&self) -> Option<&Dvl> {
        self.dvl.as_ref()
    }

    pub fn ahrs(&self) -> Option<&Ahrs> {
        self.ahrs.as_ref()
    }

    pub fn pressure(&self) -> Option<&Pressure> {
        self.pressure.as_ref()
    }

    /// Measures `truth`: once per control step, in step order.
    pub fn measure(&mut self, truth: &Truth) -> Reading {
        let rng = &mut self.rng;
        let dvl = match &mut self.dvl {
            Some(d) => d.ping(&truth.velocity, truth.altitude_m, truth.period_s, rng),
            None => Some(truth.velocity),
        };
        let ahrs = match &mut self.ahrs {
            Some(a) => a.sample(&truth.ahrs, truth.period_s, rng),
            None => truth.ahrs,
        };
        let pressure_pa = (self.pressure.as_mut())
            .and_then(|p| p.sample(truth.time_ns, truth.depth_m, truth.gravity_m_s2, rng));
        Reading {
            dvl,
            ahrs,
            pressure_pa,
        }
    }
}
