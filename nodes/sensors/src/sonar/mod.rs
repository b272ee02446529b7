//! The forward-looking sonar: a few range beams in the vehicle's horizontal plane (the
//! paper's 5 ranges, front and anterolateral), ray cast exactly against the world's
//! obstacles.
//!
//! [`Sonar::scan`] gives exact, deterministic ranges for a vehicle pose; [`SonarNoise`]
//! (seeded) adds the measurement noise in place; [`Sonar::laser_scan`] packs ranges into
//! the `sensor_msgs/LaserScan` the node publishes. The caster walks the obstacle grid
//! cell by cell along each ray (Amanatides & Woo), so the cost of a scan depends on how
//! crowded the water near the vehicle is, not on how many obstacles the world holds,
//! and a scan allocates nothing.

use auv_msgs::builtin_interfaces::Time;
use auv_msgs::sensor_msgs::LaserScan;
use auv_msgs::std_msgs::Header;
use auv_sim::geometry::ObstacleIndex;
use cast::{Grid, Ray};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use thiserror::Error;

mod cast;
#[cfg(test)]
mod tests;

/// Most rays one beam may cast: beyond this the cone is sampled finely enough and the
/// cost only grows.
pub const MAX_RAYS_PER_BEAM: usize = 63;
/// Most beams one sonar may have, so a scan's cost stays bounded.
pub const MAX_BEAMS: usize = 1024;
/// Largest mismatch between consecutive beam gaps still taken as even, deg (YAML
/// decimals such as 22.5 are exact; this only absorbs rounding).
const EVEN_SPACING_TOL_DEG: f64 = 1e-6;

/// Why a sonar configuration was refused; every variant names the offending field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SonarError {
    #[error("sonar {field} must be finite, got {value}")]
    NonFinite { field: &'static str, value: f64 },
    #[error("sonar {field} must be {requirement}, got {value}")]
    OutOfRange {
        field: &'static str,
        requirement: &'static str,
        value: f64,
    },
    #[error("sonar beam_angles_deg must hold 1 to {MAX_BEAMS} angles, got {0}")]
    BeamCount(usize),
    #[error(
        "sonar beam_angles_deg must be increasing: angle {index} ({angle_deg} deg) does not exceed the one before"
    )]
    BeamsNotIncreasing { index: usize, angle_deg: f64 },
    #[error(
        "sonar beam_angles_deg must be evenly spaced (LaserScan stores angle_min + k * angle_increment): gap {index} is {gap_deg} deg, gap 0 is {first_gap_deg} deg"
    )]
    UnevenBeams {
        index: usize,
        gap_deg: f64,
        first_gap_deg: f64,
    },
    #[error("sonar min_range_m ({min_m}) must be below max_range_m ({max_m})")]
    RangeOrder { min_m: f64, max_m: f64 },
    #[error(
        "sonar rays_per_beam must be odd (the centre ray is always cast) and 1 to {MAX_RAYS_PER_BEAM}, got {0}"
    )]
    RaysPerBeam(usize),
    #[error("sonar config: {0}")]
    Yaml(String),
}

impl SonarError {
    /// The configuration field the error is about (`"sonar"` for a malformed entry).
    pub fn field(&self) -> &'static str {
        match self {
            SonarError::NonFinite { field, .. } | SonarError::OutOfRange { field, .. } => field,
            SonarError::BeamCount(_)
            | SonarError::BeamsNotIncreasing { .. }
            | SonarError::UnevenBeams { .. } => "beam_angles_deg",
            SonarError::RangeOrder { .. } => "min_range_m",
            SonarError::RaysPerBeam(_) => "rays_per_beam",
            SonarError::Yaml(_) => "sonar",
        }
    }
}

/// Sonar mount and intrinsics: the `sonar` entry of a vehicle file's `sensors` mapping.
/// Every field may be omitted and takes the default given on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SonarConfig {
    /// Sensor origin in body FRD (x forward, y starboard, z down), m, like the rest of the
    /// vehicle file. The beams lie in the horizontal plane, so z does not change a range.
    /// Default [0, 0, 0] (the body origin).
    pub position_m: [f64; 3],
    /// Mount yaw about body z (FRD: positive turns the sensor to starboard), deg.
    /// Default 0 (looking forward).
    pub yaw_deg: f64,
    /// Beam directions from the sensor's forward axis, deg, in the ROS LaserScan
    /// convention: counter-clockwise (to port) positive. Increasing and evenly spaced,
    /// since a LaserScan only stores angle_min + k * angle_increment.
    /// Default [-60, -30, 0, 30, 60] (front and anterolateral, as in the paper).
    pub beam_angles_deg: Vec<f64>,
    /// Nearest reported range, m; anything closer reads this. Default 0.1.
    pub min_range_m: f64,
    /// Farthest reported range, m; no echo reads this. Default 10.
    pub max_range_m: f64,
    /// Full width of each beam's cone, deg. Default 3.
    pub beam_width_deg: f64,
    /// Rays sampling each cone evenly across its width, odd so the centre ray is one of
    /// them; a beam reads its nearest ray. Default 3.
    pub rays_per_beam: usize,
    /// Standard deviation of the additive Gaussian range noise, m. Default 0 (exact).
    pub range_noise_std_m: f64,
    /// Probability that a beam drops out and reads max range. Default 0.
    pub dropout_probability: f64,
    /// Publishing rate of the node, Hz (also the LaserScan's scan_time). Default 10.
    pub rate_hz: f64,
}

impl Default for SonarConfig {
    fn default() -> Self {
        SonarConfig {
            position_m: [0.0; 3],
            yaw_deg: 0.0,
            beam_angles_deg: vec![-60.0, -30.0, 0.0, 30.0, 60.0],
            min_range_m: 0.1,
            max_range_m: 10.0,
            beam_width_deg: 3.0,
            rays_per_beam: 3,
            range_noise_std_m: 0.0,
            dropout_probability: 0.0,
            rate_hz: 10.0,
        }
    }
}

fn finite(field: &'static str, value: f64) -> Result<(), SonarError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SonarError::NonFinite { field, value })
    }
}

fn require(
    field: &'static str,
    value: f64,
    requirement: &'static str,
    ok: bool,
) -> Result<(), SonarError> {
    finite(field, value)?;
    if ok {
        Ok(())
    } else {
        Err(SonarError::OutOfRange {
            field,
            requirement,
            value,
        })
    }
}

impl SonarConfig {
    /// Parses the `sonar` entry of a vehicle's `sensors` mapping and validates it; a
    /// null entry (`sonar:` with nothing under it) means all defaults.
    pub fn from_yaml(value: &serde_yaml_ng::Value) -> Result<SonarConfig, SonarError> {
        let config = if value.is_null() {
            SonarConfig::default()
        } else {
            serde_yaml_ng::from_value(value.clone()).map_err(|e| SonarError::Yaml(e.to_string()))?
        };
        config.validate()?;
        Ok(config)
    }

    /// Checks every field, so a sonar built from it casts meaningful rays.
    pub fn validate(&self) -> Result<(), SonarError> {
        for &value in &self.position_m {
            finite("position_m", value)?;
        }
        finite("yaw_deg", self.yaw_deg)?;
        let angles = &self.beam_angles_deg;
        if angles.is_empty() || angles.len() > MAX_BEAMS {
            return Err(SonarError::BeamCount(angles.len()));
        }
        for &a in angles {
            require("beam_angles_deg", a, "within [-180, 180]", a.abs() <= 180.0)?;
        }
        for (index, w) in angles.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(SonarError::BeamsNotIncreasing {
                    index: index + 1,
                    angle_deg: w[1],
                });
            }
        }
        if let [a0, a1, ..] = angles[..] {
            let first_gap_deg = a1 - a0;
            for (index, w) in angles.windows(2).enumerate() {
                let gap_deg = w[1] - w[0];
                if (gap_deg - first_gap_deg).abs() > EVEN_SPACING_TOL_DEG {
                    return Err(SonarError::UnevenBeams {
                        index,
                        gap_deg,
                        first_gap_deg,
                    });
                }
            }
        }
        let (min_m, max_m) = (self.min_range_m, self.max_range_m);
        require("min_range_m", min_m, "at least 0", min_m >= 0.0)?;
        require("max_range_m", max_m, "positive", max_m > 0.0)?;
        if min_m >= max_m {
            return Err(SonarError::RangeOrder { min_m, max_m });
        }
        let w = self.beam_width_deg;
        require(
            "beam_width_deg",
            w,
            "in [0, 180)",
            (0.0..180.0).contains(&w),
        )?;
        let n = self.rays_per_beam;
        if n.is_multiple_of(2) || n > MAX_RAYS_PER_BEAM {
            return Err(SonarError::RaysPerBeam(n));
        }
        let s = self.range_noise_std_m;
        require("range_noise_std_m", s, "at least 0", s >= 0.0)?;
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

/// A validated sonar with its ray directions precomputed, so a scan needs one sin/cos.
#[derive(Debug, Clone)]
pub struct Sonar {
    config: SonarConfig,
    /// Sensor origin in body FLU x-y, m.
    mount_flu_m: [f64; 2],
    /// Unit ray directions in body FLU x-y, `rays_per_beam` per beam, beam by beam,
    /// each beam's centre ray first.
    rays_flu: Vec<[f64; 2]>,
}

impl Sonar {
    /// Validates `config` and precomputes the rays' directions in the body frame.
    pub fn new(config: SonarConfig) -> Result<Sonar, SonarError> {
        config.validate()?;
        let [x, y_frd, _] = config.position_m;
        // FRD -> FLU flips y; a mount yaw to starboard (FRD positive) is negative in FLU.
        let mount_flu_m = [x, -y_frd];
        let mount_yaw = -config.yaw_deg.to_radians();
        let n = config.rays_per_beam;
        let width = config.beam_width_deg.to_radians();
        let offset = |k: usize| {
            if n == 1 {
                0.0
            } else {
                width * (k as f64 / (n - 1) as f64 - 0.5)
            }
        };
        // The centre ray first: its hit bounds the search of the others.
        let order = move |j: usize| (j + (n - 1) / 2) % n;
        let rays_flu = config
            .beam_angles_deg
            .iter()
            .flat_map(|beam| (0..n).map(move |j| (*beam, order(j))))
            .map(|(beam, k)| {
                let (s, c) = (mount_yaw + beam.to_radians() + offset(k)).sin_cos();
                [c, s]
            })
            .collect();
        Ok(Sonar {
            config,
            mount_flu_m,
            rays_flu,
        })
    }

    pub fn config(&self) -> &SonarConfig {
        &self.config
    }

    /// Number of beams, i.e. of ranges a scan writes.
    pub fn beam_count(&self) -> usize {
        self.config.beam_angles_deg.len()
    }

    /// A noise source for this sonar's ranges, seeded so a run can be replayed.
    pub fn noise(&self, seed: u64) -> SonarNoise {
        SonarNoise::from_valid(&self.config, seed)
    }

    /// Exact ranges, m, for the vehicle at (`x_m`, `y_m`) in world ENU heading `yaw_rad`
    /// (ENU: counter-clockwise from east; the body's forward axis), one per beam into
    /// `out` (beam k into `out[k]`; a shorter `out` gets the first beams, a longer one
    /// keeps its tail).
    ///
    /// Each range is the nearest echo of the beam's rays, clamped to
    /// [min_range_m, max_range_m]; no echo within max range reads max_range_m. A sensor
    /// origin on or inside a circle or polygon (or on a segment) reads distance 0, hence
    /// min_range_m: the hull already touches the rock. A non-finite pose reads NaN (an
    /// erroneous measurement, as REP-117 has it), never a made-up range.
    pub fn scan(&self, index: &ObstacleIndex, x_m: f64, y_m: f64, yaw_rad: f64, out: &mut [f64]) {
        let (min_m, max_m) = (self.config.min_range_m, self.config.max_range_m);
        if !(x_m.is_finite() && y_m.is_finite() && yaw_rad.is_finite()) {
            out.iter_mut()
                .take(self.beam_count())
                .for_each(|r| *r = f64::NAN);
            return;
        }
        let (s, c) = yaw_rad.sin_cos();
        let [mx, my] = self.mount_flu_m;
        let origin = [x_m + c * mx - s * my, y_m + s * mx + c * my];
        let grid = Grid::new(index);
        let per_beam = self.config.rays_per_beam;
        let ray = |&[dx, dy]: &[f64; 2]| Ray::new(origin, [c * dx - s * dy, s * dx + c * dy]);
        for (rays, slot) in self.rays_flu.chunks_exact(per_beam).zip(out.iter_mut()) {
            // Rays go in groups of up to 3 that share one grid walk's obstacle tests.
            let mut best = max_m;
            for group in rays.chunks(3) {
                best = match group {
                    [a, b, c] => grid.cast(&[ray(a), ray(b), ray(c)], best),
                    [a, b] => grid.cast(&[ray(a), ray(b)], best),
                    [a] => grid.cast(&[ray(a)], best),
                    _ => best,
                };
            }
            *slot = if best < min_m { min_m } else { best };
        }
    }

    /// The ROS message for one scan: beam angles in the sensor frame `frame_id` (the
    /// mount yaw lives in its transform), range limits, scan_time = 1 / rate_hz, ranges
    /// as f32, no intensities.
    pub fn laser_scan(&self, ranges: &[f64], stamp: Time, frame_id: &str) -> LaserScan {
        let angles = &self.config.beam_angles_deg;
        let first = angles.first().copied().unwrap_or(0.0);
        let last = angles.last().copied().unwrap_or(first);
        let increment = if angles.len() > 1 {
            (last - first) / (angles.len() - 1) as f64
        } else {
            0.0
        };
        LaserScan {
            header: Header {
                stamp,
                frame_id: frame_id.to_owned(),
            },
            angle_min: first.to_radians() as f32,
            angle_max: last.to_radians() as f32,
            angle_increment: increment.to_radians() as f32,
            time_increment: 0.0,
            scan_time: (1.0 / self.config.rate_hz) as f32,
            range_min: self.config.min_range_m as f32,
            range_max: self.config.max_range_m as f32,
            ranges: ranges.iter().map(|&r| r as f32).collect(),
            intensities: Vec::new(),
        }
    }
}

/// Seeded measurement noise: additive Gaussian range error (clamped back into the range
/// limits) and dropouts that read max range. Every beam draws the same random numbers
/// whatever the settings, so one seed gives one noise stream.
#[derive(Debug, Clone)]
pub struct SonarNoise {
    rng: Pcg64Mcg,
    std_m: f64,
    dropout_probability: f64,
    min_m: f64,
    max_m: f64,
}

impl SonarNoise {
    /// Noise for ranges of a sonar configured by `config`.
    pub fn new(config: &SonarConfig, seed: u64) -> Result<SonarNoise, SonarError> {
        config.validate()?;
        Ok(SonarNoise::from_valid(config, seed))
    }

    fn from_valid(config: &SonarConfig, seed: u64) -> SonarNoise {
        SonarNoise {
            rng: Pcg64Mcg::seed_from_u64(seed),
            std_m: config.range_noise_std_m,
            dropout_probability: config.dropout_probability,
            min_m: config.min_range_m,
            max_m: config.max_range_m,
        }
    }

    /// Adds noise to exact ranges in place (m). An erroneous (NaN) range stays NaN.
    pub fn apply(&mut self, ranges: &mut [f64]) {
        for r in ranges {
            let u: f64 = self.rng.random();
            let z: f64 = StandardNormal.sample(&mut self.rng);
            if r.is_nan() {
                continue;
            }
            let noisy = if u < self.dropout_probability {
                self.max_m
            } else {
                *r + self.std_m * z
            };
            *r = if noisy < self.min_m {
                self.min_m
            } else if noisy > self.max_m {
                self.max_m
            } else {
                noisy
            };
        }
    }
}
