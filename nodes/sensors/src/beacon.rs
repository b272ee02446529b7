//! The acoustic beacon receiver: each waypoint carries a pinger, and the vehicle's
//! receiver (a USBL head) measures the range and bearing to the pinger of the waypoint
//! it is heading for. No absolute position is involved: a fix is where the beacon lies
//! in the vehicle's own frame.
//!
//! [`Beacon::measure`] gives a fix for a pose: exact geometry, then the episode's
//! seeded [`BeaconNoise`] (Gaussian range and bearing errors, dropouts), or none when
//! the pinger is out of range or the reply was lost. [`Beacon::point_stamped`] packs a
//! fix into the `geometry_msgs/PointStamped` the node publishes (the beacon's position
//! in body FLU, z = 0: the receiver works in the horizontal plane like the sonar).

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Point, PointStamped};
use auv_msgs::std_msgs::Header;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Mixed into the episode seed so the beacon's noise is independent of the sonar's.
const NOISE_STREAM: u64 = 0xBEAC_0000_0000_0001;

/// Why a beacon configuration was refused; every variant names the offending field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BeaconError {
    #[error("beacon {field} must be {requirement}, got {value}")]
    OutOfRange {
        field: &'static str,
        requirement: &'static str,
        value: f64,
    },
    #[error("beacon config: {0}")]
    Yaml(String),
}

/// The `beacon` entry of a vehicle file's `sensors` mapping. Every field may be
/// omitted and takes the default given on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeaconConfig {
    /// Receiver position in body FRD (x forward, y starboard, z down), m. Default [0, 0, 0].
    pub position_m: [f64; 3],
    /// Farthest pinger the receiver hears, m; beyond it there is no fix. Default 150.
    pub max_range_m: f64,
    /// Standard deviation of the additive Gaussian range error, m. Default 0.1.
    pub range_noise_std_m: f64,
    /// Standard deviation of the additive Gaussian bearing error, deg. Default 2.
    pub bearing_noise_std_deg: f64,
    /// Probability that a fix is lost (no message that cycle). Default 0.1.
    pub dropout_probability: f64,
    /// Fix rate of the node, Hz. Default 10.
    pub rate_hz: f64,
}

impl Default for BeaconConfig {
    fn default() -> Self {
        BeaconConfig {
            position_m: [0.0; 3],
            max_range_m: 150.0,
            range_noise_std_m: 0.1,
            bearing_noise_std_deg: 2.0,
            dropout_probability: 0.1,
            rate_hz: 10.0,
        }
    }
}

fn require(
    field: &'static str,
    value: f64,
    requirement: &'static str,
    ok: bool,
) -> Result<(), BeaconError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(BeaconError::OutOfRange {
            field,
            requirement,
            value,
        })
    }
}

impl BeaconConfig {
    /// Parses the `beacon` entry of a vehicle's `sensors` mapping and validates it; a
    /// null entry means all defaults.
    pub fn from_yaml(value: &serde_yaml_ng::Value) -> Result<BeaconConfig, BeaconError> {
        let config = if value.is_null() {
            BeaconConfig::default()
        } else {
            serde_yaml_ng::from_value(value.clone())
                .map_err(|e| BeaconError::Yaml(e.to_string()))?
        };
        config.validate()?;
        Ok(config)
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), BeaconError> {
        for &v in &self.position_m {
            require("position_m", v, "finite", true)?;
        }
        let r = self.max_range_m;
        require("max_range_m", r, "positive", r > 0.0)?;
        let s = self.range_noise_std_m;
        require("range_noise_std_m", s, "at least 0", s >= 0.0)?;
        let b = self.bearing_noise_std_deg;
        require(
            "bearing_noise_std_deg",
            b,
            "in [0, 180]",
            (0.0..=180.0).contains(&b),
        )?;
        let p = self.dropout_probability;
        require(
            "dropout_probability",
            p,
            "in [0, 1]",
            (0.0..=1.0).contains(&p),
        )?;
        require("rate_hz", self.rate_hz, "positive", self.rate_hz > 0.0)?;
        Ok(())
    }
}

/// The seeded measurement errors of one episode.
#[derive(Debug, Clone)]
pub struct BeaconNoise {
    rng: Pcg64Mcg,
}

impl BeaconNoise {
    pub fn new(episode_seed: u64) -> BeaconNoise {
        BeaconNoise {
            rng: Pcg64Mcg::seed_from_u64(episode_seed ^ NOISE_STREAM),
        }
    }
}

/// Where the beacon lies in the vehicle's horizontal plane, body FLU, m.
pub type Fix = [f64; 2];

/// A validated beacon receiver.
#[derive(Debug, Clone)]
pub struct Beacon {
    config: BeaconConfig,
}

impl Beacon {
    pub fn new(config: BeaconConfig) -> Result<Beacon, BeaconError> {
        config.validate()?;
        Ok(Beacon { config })
    }

    pub fn config(&self) -> &BeaconConfig {
        &self.config
    }

    /// The fix of the pinger at `beacon_m` (world ENU x-y) for a vehicle at
    /// `position_m` (world ENU x-y) heading `yaw_rad` (ENU), with the episode's noise;
    /// `None` when it is out of range or the fix was lost. Draws the same number of
    /// random values whatever happens, so one lost fix does not shift the noise of
    /// the rest of the episode.
    pub fn measure(
        &self,
        position_m: [f64; 2],
        yaw_rad: f64,
        beacon_m: [f64; 2],
        noise: &mut BeaconNoise,
    ) -> Option<Fix> {
        let c = &self.config;
        let (s, co) = yaw_rad.sin_cos();
        // The receiver's mount: body FRD -> FLU flips y.
        let mx = position_m[0] + co * c.position_m[0] + s * c.position_m[1];
        let my = position_m[1] + s * c.position_m[0] - co * c.position_m[1];
        let (dx, dy) = (beacon_m[0] - mx, beacon_m[1] - my);
        let range = dx.hypot(dy);
        let bearing = dy.atan2(dx) - yaw_rad;
        let n_range: f64 = StandardNormal.sample(&mut noise.rng);
        let n_bearing: f64 = StandardNormal.sample(&mut noise.rng);
        let lost = noise.rng.random::<f64>() < c.dropout_probability;
        if lost || range > c.max_range_m {
            return None;
        }
        let r = (range + c.range_noise_std_m * n_range).max(0.0);
        let b = bearing + c.bearing_noise_std_deg.to_radians() * n_bearing;
        Some([r * b.cos(), r * b.sin()])
    }

    /// A fix as the node publishes it, in `frame` (the vehicle's base_link).
    pub fn point_stamped(fix: Fix, stamp: Time, frame: &str) -> PointStamped {
        PointStamped {
            header: Header::new(stamp, frame),
            point: Point {
                x: fix[0],
                y: fix[1],
                z: 0.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn exact() -> Beacon {
        Beacon::new(BeaconConfig {
            range_noise_std_m: 0.0,
            bearing_noise_std_deg: 0.0,
            dropout_probability: 0.0,
            ..BeaconConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn fixes_are_in_the_body_frame() {
        let b = exact();
        let mut n = BeaconNoise::new(1);
        // Heading north, a beacon 10 m east lies 10 m to starboard (FLU y < 0).
        let f = b
            .measure([0.0, 0.0], FRAC_PI_2, [10.0, 0.0], &mut n)
            .unwrap();
        assert!((f[0]).abs() < 1e-9 && (f[1] + 10.0).abs() < 1e-9, "{f:?}");
        // A receiver mounted 1 m forward is 1 m closer to a beacon ahead.
        let fwd = Beacon::new(BeaconConfig {
            position_m: [1.0, 0.0, 0.0],
            ..exact().config().clone()
        })
        .unwrap();
        let f = fwd.measure([0.0, 0.0], 0.0, [10.0, 0.0], &mut n).unwrap();
        assert!((f[0] - 9.0).abs() < 1e-9 && f[1].abs() < 1e-9, "{f:?}");
        // Out of range: no fix.
        assert!(b.measure([0.0, 0.0], 0.0, [200.0, 0.0], &mut n).is_none());
    }

    #[test]
    fn noise_and_dropouts_follow_the_config_and_the_seed() {
        let b = Beacon::new(BeaconConfig::default()).unwrap();
        let run = |seed| {
            let mut n = BeaconNoise::new(seed);
            (0..2000)
                .map(|_| b.measure([0.0, 0.0], 0.0, [30.0, 0.0], &mut n))
                .collect::<Vec<_>>()
        };
        let fixes = run(7);
        assert_eq!(fixes, run(7), "same seed, same fixes");
        assert_ne!(fixes, run(8));
        let got: Vec<Fix> = fixes.iter().flatten().copied().collect();
        let lost = 1.0 - got.len() as f64 / 2000.0;
        assert!((lost - 0.1).abs() < 0.03, "dropout rate {lost}");
        let ranges: Vec<f64> = got.iter().map(|f| f[0].hypot(f[1])).collect();
        let mean = ranges.iter().sum::<f64>() / ranges.len() as f64;
        let sd =
            (ranges.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / ranges.len() as f64).sqrt();
        assert!(
            (mean - 30.0).abs() < 0.02 && (sd - 0.1).abs() < 0.02,
            "{mean} {sd}"
        );
        let bearings: Vec<f64> = got.iter().map(|f| f[1].atan2(f[0]).to_degrees()).collect();
        let sd_b = (bearings.iter().map(|b| b * b).sum::<f64>() / bearings.len() as f64).sqrt();
        assert!((sd_b - 2.0).abs() < 0.2, "bearing sd {sd_b} deg");
    }

    #[test]
    fn bad_configs_name_their_field() {
        for (yaml, field) in [
            ("max_range_m: 0", "max_range_m"),
            ("dropout_probability: 1.5", "dropout_probability"),
            ("range_noise_std_m: .nan", "range_noise_std_m"),
            ("rate_hz: -1", "rate_hz"),
        ] {
            let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(yaml).unwrap();
            let e = BeaconConfig::from_yaml(&v).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str("rnage: 3").unwrap();
        assert!(
            BeaconConfig::from_yaml(&v)
                .unwrap_err()
                .to_string()
                .contains("rnage")
        );
        assert!(BeaconConfig::from_yaml(&serde_yaml_ng::Value::Null).is_ok());
    }
}
