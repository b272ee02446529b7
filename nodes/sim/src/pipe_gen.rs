//! Seeded procedural pipelines: from (0, 0) heading east, straight runs alternating
//! with circular bends of random angle and side, sampled into the centre-line
//! polyline a fixed pipeline is written as. A new pipe every episode is what a
//! pipeline-following policy must handle to be evaluated on pipes it never saw.

use crate::scenario::PipeSpec;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Generator settings; every field may be omitted in YAML and then takes its default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipeGenConfig {
    /// Centre-line length, m, at least (a bend in progress is finished). Default 220.
    pub length_m: f64,
    /// [min, max] length of a straight run, m. Default [10, 40].
    pub straight_range_m: [f64; 2],
    /// [min, max] turn of a bend, deg; each bend turns left or right at random.
    /// Default [15, 60].
    pub bend_range_deg: [f64; 2],
    /// Radius of the bends' arcs, m. Default 10.
    pub bend_radius_m: f64,
    /// Fraction of the bends that are corners instead of arcs: the whole turn at one
    /// point, as where two straight pipes are joined by a fitting (pipeline_bend's
    /// 60 degree corner). Default 0.
    pub corner_fraction: f64,
    /// Spacing of the polyline's points along arcs, m. Default 2.
    pub spacing_m: f64,
    pub diameter_m: f64,
    /// Base colour, linear RGB in [0, 1]. Default [0.8, 0.7, 0.2].
    pub color_rgb: [f64; 3],
    /// Fraction of the diameter below the seabed, [0, 1). Default 0.
    pub burial_fraction: f64,
}

impl Default for PipeGenConfig {
    fn default() -> PipeGenConfig {
        PipeGenConfig {
            length_m: 220.0,
            straight_range_m: [10.0, 40.0],
            bend_range_deg: [15.0, 60.0],
            bend_radius_m: 10.0,
            corner_fraction: 0.0,
            spacing_m: 2.0,
            diameter_m: 0.5,
            color_rgb: [0.8, 0.7, 0.2],
            burial_fraction: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
#[error("{0}")]
pub struct PipeGenError(String);

impl PipeGenConfig {
    pub fn validate(&self) -> Result<(), PipeGenError> {
        let bad = |m: &str| Err(PipeGenError(m.into()));
        let range = |r: [f64; 2]| r.iter().all(|v| v.is_finite()) && r[0] > 0.0 && r[0] <= r[1];
        if !(self.length_m.is_finite() && self.length_m > 0.0) {
            return bad("length_m must be finite and above 0");
        }
        if !range(self.straight_range_m) {
            return bad("straight_range_m: 0 < min <= max, finite");
        }
        if !(range(self.bend_range_deg) && self.bend_range_deg[1] <= 180.0) {
            return bad("bend_range_deg: 0 < min <= max <= 180");
        }
        if !(self.bend_radius_m.is_finite() && self.bend_radius_m > 0.0) {
            return bad("bend_radius_m must be finite and above 0");
        }
        if !(0.0..=1.0).contains(&self.corner_fraction) {
            return bad("corner_fraction must be in [0, 1]");
        }
        if !(self.spacing_m.is_finite() && self.spacing_m > 0.0) {
            return bad("spacing_m must be finite and above 0");
        }
        if !(self.diameter_m.is_finite()
            && self.diameter_m > 0.0
            && (0.0..1.0).contains(&self.burial_fraction)
            && self.color_rgb.iter().all(|c| (0.0..=1.0).contains(c)))
        {
            return bad("diameter_m > 0, burial_fraction in [0, 1), color_rgb in [0, 1]");
        }
        Ok(())
    }
}

/// The pipe of one world seed.
pub fn generate(config: &PipeGenConfig, seed: u64) -> PipeSpec {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut points = vec![[0.0, 0.0]];
    let (mut x, mut y, mut heading) = (0.0f64, 0.0f64, 0.0f64);
    let mut length = 0.0;
    let [s0, s1] = config.straight_range_m;
    let [b0, b1] = config.bend_range_deg;
    while length < config.length_m {
        let straight = rng.random_range(s0..=s1).min(config.length_m - length);
        x += straight * heading.cos();
        y += straight * heading.sin();
        points.push([x, y]);
        length += straight;
        if length >= config.length_m {
            break;
        }
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let turn = side * rng.random_range(b0..=b1).to_radians();
        // Drawn only when corners are asked for, so pipes without them stay as they
        // were.
        if config.corner_fraction > 0.0 && rng.random_bool(config.corner_fraction) {
            heading += turn;
            continue;
        }
        let r = config.bend_radius_m;
        let arc = r * turn.abs();
        let pieces = (arc / config.spacing_m).ceil().max(1.0) as usize;
        // The arc's centre is r to the turning side; each piece turns turn / pieces.
        let (cx, cy) = (x - side * r * heading.sin(), y + side * r * heading.cos());
        let start = heading - side * std::f64::consts::FRAC_PI_2;
        for k in 1..=pieces {
            let a = start + turn * k as f64 / pieces as f64;
            points.push([cx + r * a.cos(), cy + r * a.sin()]);
        }
        heading += turn;
        let last = points[points.len() - 1];
        (x, y) = (last[0], last[1]);
        length += arc;
    }
    PipeSpec {
        points_m: points,
        diameter_m: config.diameter_m,
        color_rgb: config.color_rgb,
        burial_fraction: config.burial_fraction,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipes_are_as_long_as_asked_and_seeded() {
        let c = PipeGenConfig::default();
        let a = generate(&c, 7);
        assert_eq!(a, generate(&c, 7));
        assert_ne!(a.points_m, generate(&c, 8).points_m);
        let len: f64 = a
            .points_m
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        // Arc chords are a little shorter than the arcs; a last bend may run over.
        let bend = c.bend_radius_m * c.bend_range_deg[1].to_radians();
        assert!(len > 0.99 * c.length_m && len <= c.length_m + bend, "{len}");
        assert!(a.points_m.windows(2).all(|w| w[0] != w[1]));
    }

    /// The first segment's heading and the turn at every vertex after it, rad.
    fn turns(points: &[[f64; 2]]) -> (f64, Vec<f64>) {
        let headings: Vec<f64> = points
            .windows(2)
            .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
            .collect();
        let turns = headings
            .windows(2)
            .map(|h| {
                (h[1] - h[0] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI
            })
            .collect();
        (headings[0], turns)
    }

    #[test]
    fn bends_turn_within_the_range() {
        let c = PipeGenConfig::default();
        for seed in 0..20 {
            let (first, bends) = turns(&generate(&c, seed).points_m);
            assert!(first.abs() < 1e-12, "starts east");
            // No corner turns more than one arc piece's worth.
            let piece = c.spacing_m / c.bend_radius_m + 1e-9;
            for d in bends {
                assert!(d.abs() <= piece, "seed {seed}: corner of {d} rad");
            }
        }
    }

    #[test]
    fn corners_turn_at_one_point() {
        let c = PipeGenConfig {
            corner_fraction: 0.5,
            ..Default::default()
        };
        let (mut corners, mut arcs) = (0, 0);
        for seed in 0..20 {
            let piece = c.spacing_m / c.bend_radius_m + 1e-9;
            for d in turns(&generate(&c, seed).points_m).1 {
                if d.abs() > piece {
                    corners += 1;
                    let deg = d.abs().to_degrees();
                    assert!((15.0 - 1e-6..=60.0 + 1e-6).contains(&deg), "{deg}");
                } else if d.abs() > 1e-9 {
                    arcs += 1;
                }
            }
        }
        assert!(
            corners > 20 && arcs > 20,
            "{corners} corners, {arcs} arc pieces"
        );
        // Without corners the stream is what it always was.
        let plain = PipeGenConfig::default();
        let with_zero = PipeGenConfig {
            corner_fraction: 0.0,
            ..Default::default()
        };
        assert_eq!(generate(&plain, 3), generate(&with_zero, 3));
    }

    #[test]
    fn bad_settings_are_named() {
        let c = PipeGenConfig {
            bend_range_deg: [30.0, 10.0],
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().0.contains("bend_range_deg"));
    }
}
