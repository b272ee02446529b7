//! A Doppler velocity log: bottom-track velocity in the body frame with white noise,
//! a scale-factor error and a bias drawn per episode, and bottom lock lost above its
//! maximum altitude and at random (a lost ping carries no velocity, as COLA2's DVL
//! message marks an invalid measurement so it can be disregarded).

use super::{check, normal};
use nalgebra::Vector3;
use rand_pcg::Pcg64Mcg;
use serde::Deserialize;

/// The `sensors.dvl` section of a vehicle file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DvlConfig {
    /// Pings per second; girona_sim pings once per control period, so this must be
    /// the scenario's control rate.
    pub rate_hz: f64,
    /// White noise on each body axis, per ping, m/s.
    pub noise_std_m_s: f64,
    /// Scale-factor error (fraction of the speed) drawn per episode: sound-speed and
    /// alignment error.
    pub scale_factor_std: f64,
    /// Bias on each axis drawn per episode, m/s.
    pub bias_std_m_s: f64,
    /// Bottom lock is lost above this altitude over the seabed, m.
    pub max_altitude_m: f64,
    /// Chance per ping that a locked DVL loses the bottom (soft or steep seabed,
    /// fish, aeration).
    pub dropout_probability: f64,
    /// How long a random loss lasts on average, s.
    pub dropout_mean_s: f64,
}

impl DvlConfig {
    pub fn validate(&self) -> Result<(), String> {
        check("dvl.rate_hz", self.rate_hz, |v| v > 0.0)?;
        check("dvl.noise_std_m_s", self.noise_std_m_s, |v| v >= 0.0)?;
        check("dvl.scale_factor_std", self.scale_factor_std, |v| {
            (0.0..0.5).contains(&v)
        })?;
        check("dvl.bias_std_m_s", self.bias_std_m_s, |v| v >= 0.0)?;
        check("dvl.max_altitude_m", self.max_altitude_m, |v| v > 0.0)?;
        check("dvl.dropout_probability", self.dropout_probability, |v| {
            (0.0..1.0).contains(&v)
        })?;
        check("dvl.dropout_mean_s", self.dropout_mean_s, |v| v > 0.0)
    }
}

/// One episode's DVL.
#[derive(Debug, Clone)]
pub struct Dvl {
    config: DvlConfig,
    scale: f64,
    bias: Vector3<f64>,
    /// A random loss of lock is in progress.
    lost: bool,
}

impl Dvl {
    /// This episode's scale factor and bias, drawn from `rng`.
    pub fn new(config: DvlConfig, rng: &mut Pcg64Mcg) -> Dvl {
        let scale = config.scale_factor_std * normal(rng);
        let b = config.bias_std_m_s;
        let bias = Vector3::new(b * normal(rng), b * normal(rng), b * normal(rng));
        Dvl {
            config,
            scale,
            bias,
            lost: false,
        }
    }

    pub fn config(&self) -> &DvlConfig {
        &self.config
    }

    /// One ping over `period_s` at body velocity `v` (FLU, m/s) and `altitude_m` over
    /// the seabed (none: a world without one, always in range): the measured velocity,
    /// or none without bottom lock.
    pub fn ping(
        &mut self,
        v: &Vector3<f64>,
        altitude_m: Option<f64>,
        period_s: f64,
        rng: &mut Pcg64Mcg,
    ) -> Option<Vector3<f64>> {
        let u: f64 = rand::RngExt::random(rng);
        self.lost = match self.lost {
            false => u < self.config.dropout_probability,
            true => u >= (period_s / self.config.dropout_mean_s).min(1.0),
        };
        let noise = self.config.noise_std_m_s;
        let measured = v * (1.0 + self.scale)
            + self.bias
            + Vector3::new(
                noise * normal(rng),
                noise * normal(rng),
                noise * normal(rng),
            );
        let in_range = altitude_m.is_none_or(|a| a <= self.config.max_altitude_m);
        (in_range && !self.lost).then_some(measured)
    }
}
