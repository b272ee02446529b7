//! A pressure depth sensor: absolute pressure of the water column above it plus the
//! atmosphere, with white noise, at its own rate.

use super::{check, normal};
use rand_pcg::Pcg64Mcg;
use serde::Deserialize;

/// Standard atmosphere, Pa.
const ATMOSPHERE_PA: f64 = 101_325.0;

/// The `sensors.pressure` section of a vehicle file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureConfig {
    /// Readings per second (at most the control rate).
    pub rate_hz: f64,
    /// White noise, Pa (100 Pa is about 1 cm of water).
    pub noise_std_pa: f64,
    /// The water the vehicle is in, kg/m^3 (as its buoyancy section).
    pub water_density_kg_m3: f64,
    /// Air pressure on the surface, Pa.
    #[serde(default = "atmosphere")]
    pub atmosphere_pa: f64,
}

fn atmosphere() -> f64 {
    ATMOSPHERE_PA
}

impl PressureConfig {
    pub fn validate(&self) -> Result<(), String> {
        check("pressure.rate_hz", self.rate_hz, |v| v > 0.0)?;
        check("pressure.noise_std_pa", self.noise_std_pa, |v| v >= 0.0)?;
        check(
            "pressure.water_density_kg_m3",
            self.water_density_kg_m3,
            |v| v > 0.0,
        )?;
        check("pressure.atmosphere_pa", self.atmosphere_pa, |v| v >= 0.0)
    }

    /// The pressure at `depth_m` without noise, Pa.
    pub fn pressure_at(&self, depth_m: f64, gravity_m_s2: f64) -> f64 {
        self.atmosphere_pa + self.water_density_kg_m3 * gravity_m_s2 * depth_m.max(0.0)
    }

    /// The depth a pressure reading means, m: what a consumer of the reading computes.
    pub fn depth_of(&self, pressure_pa: f64, gravity_m_s2: f64) -> f64 {
        (pressure_pa - self.atmosphere_pa) / (self.water_density_kg_m3 * gravity_m_s2)
    }
}

/// One episode's pressure sensor.
#[derive(Debug, Clone)]
pub struct Pressure {
    config: PressureConfig,
    period_ns: u64,
    last_ns: Option<u64>,
}

impl Pressure {
    pub fn new(config: PressureConfig) -> Pressure {
        Pressure {
            period_ns: (1e9 / config.rate_hz).round() as u64,
            config,
            last_ns: None,
        }
    }

    /// A new episode reads at once (its first state may share the old one's stamp).
    pub fn reset(&mut self) {
        self.last_ns = None;
    }

    pub fn config(&self) -> &PressureConfig {
        &self.config
    }

    /// The reading at `time_ns` if one is due (the first at once, then one per
    /// period), Pa.
    pub fn sample(
        &mut self,
        time_ns: u64,
        depth_m: f64,
        gravity_m_s2: f64,
        rng: &mut Pcg64Mcg,
    ) -> Option<f64> {
        // 1 ms of slack, so a 10 Hz sensor on a 10 Hz simulator reads every step.
        let due = self
            .last_ns
            .is_none_or(|last| time_ns < last || time_ns + 1_000_000 >= last + self.period_ns);
        if !due {
            return None;
        }
        self.last_ns = Some(time_ns);
        let noise = self.config.noise_std_pa * normal(rng);
        Some(self.config.pressure_at(depth_m, gravity_m_s2) + noise)
    }
}
