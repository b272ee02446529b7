//! Obstacle-avoidance reward (paper eq. 5-6):
//! r = r_alive + r_vel + r_arrival + r_impatience, or r_collision when colliding, with
//! r_alive = w_alive * sum(d_i), r_vel = -(l1 (u - u_d)^2 + l2 v^2 + l3 r^2),
//! r_arrival a bonus on the step a waypoint is reached and r_impatience a constant
//! cost per step. "Colliding" is any sonar range below `collision_range_m`, or the
//! simulator's COLLISION event (the hull can touch what no beam sees).

use super::{InputError, Term, Terms, WeightError, check_weights, finite};
use serde::{Deserialize, Serialize};

/// Weights and thresholds (the YAML `obstacle:` section). Penalties and bonuses are
/// magnitudes; the terms carry the sign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleRewardParams {
    /// A range below this is a collision, m (default 0.3).
    pub collision_range_m: f64,
    /// r_collision = -collision_penalty (default 20).
    pub collision_penalty: f64,
    /// r_alive per metre of summed range, 1/m (default 0.002: five beams at the
    /// 10 m maximum give 0.1 per step).
    pub alive_per_m: f64,
    /// Target surge u_d, m/s (default 0.5).
    pub target_surge_m_s: f64,
    /// l1, l2, l3 of eq. 6, per (m/s)^2 and per (rad/s)^2 (default 1, 1, 1).
    pub surge_weight: f64,
    pub sway_weight: f64,
    pub yaw_rate_weight: f64,
    /// r_arrival on WAYPOINT_REACHED (default 50).
    pub arrival_bonus: f64,
    /// r_impatience = -impatience_per_step (default 0.05).
    pub impatience_per_step: f64,
    /// Beyond the paper, for beacon models: r_approach = approach_per_m times the
    /// metres the beacon's range shrank since its previous fix, 1/m (default 0: no
    /// such term, the paper's reward). Summed over a leg it telescopes to the distance
    /// closed, so range noise does not accumulate.
    pub approach_per_m: f64,
    /// Beyond the paper: r_proximity = -proximity_weight * (1 - d_min /
    /// proximity_range_m) while the nearest range d_min is below proximity_range_m, m
    /// (default 0: no such term). It costs passing close at speed before a collision
    /// does, which a policy whose beams miss what lies abeam otherwise learns only by
    /// crashing.
    pub proximity_range_m: f64,
    /// The cost at range 0, per step (default 0).
    pub proximity_weight: f64,
}

impl Default for ObstacleRewardParams {
    fn default() -> ObstacleRewardParams {
        ObstacleRewardParams {
            collision_range_m: 0.3,
            collision_penalty: 20.0,
            alive_per_m: 0.002,
            target_surge_m_s: 0.5,
            surge_weight: 1.0,
            sway_weight: 1.0,
            yaw_rate_weight: 1.0,
            arrival_bonus: 50.0,
            impatience_per_step: 0.05,
            approach_per_m: 0.0,
            proximity_range_m: 0.0,
            proximity_weight: 0.0,
        }
    }
}

impl ObstacleRewardParams {
    /// Every weight finite; thresholds, penalties and weights non-negative.
    pub fn validate(&self) -> Result<(), WeightError> {
        let all = [
            ("collision_range_m", self.collision_range_m),
            ("collision_penalty", self.collision_penalty),
            ("alive_per_m", self.alive_per_m),
            ("target_surge_m_s", self.target_surge_m_s),
            ("surge_weight", self.surge_weight),
            ("sway_weight", self.sway_weight),
            ("yaw_rate_weight", self.yaw_rate_weight),
            ("arrival_bonus", self.arrival_bonus),
            ("impatience_per_step", self.impatience_per_step),
            ("approach_per_m", self.approach_per_m),
            ("proximity_range_m", self.proximity_range_m),
            ("proximity_weight", self.proximity_weight),
        ];
        let non_negative: Vec<&str> = all
            .iter()
            .map(|p| p.0)
            .filter(|&n| n != "target_surge_m_s")
            .collect();
        check_weights("obstacle", &all, &non_negative)
    }
}

/// One control step's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleStep<'a> {
    /// Sonar ranges, m; +inf (no return) counts as `max_range_m`, -inf (too close to
    /// measure, REP 117) as 0.
    pub ranges: &'a [f64],
    pub max_range_m: f64,
    /// Body velocities: surge and sway, m/s; yaw rate, rad/s.
    pub surge_m_s: f64,
    pub sway_m_s: f64,
    pub yaw_rate_rad_s: f64,
    /// A WAYPOINT_REACHED event fell in this step.
    pub waypoint_reached: bool,
    /// A COLLISION event fell in this step.
    pub hull_collision: bool,
    /// How far the beacon's range shrank since its previous fix of the same waypoint,
    /// m (0 without a beacon or a fix).
    pub beacon_progress_m: f64,
}

/// The reward of one step.
pub fn obstacle_reward(
    params: &ObstacleRewardParams,
    step: &ObstacleStep,
) -> Result<Terms, InputError> {
    if step.ranges.is_empty() {
        return Err(InputError::NoRanges);
    }
    let max_range = finite("sonar range_max", step.max_range_m)?;
    let mut sum = 0.0;
    let mut nearest = f64::INFINITY;
    for &d in step.ranges {
        let d = match d {
            f64::INFINITY => max_range,
            f64::NEG_INFINITY => 0.0,
            d => finite("sonar range", d)?,
        };
        sum += d;
        nearest = nearest.min(d);
    }
    let u = finite("surge velocity", step.surge_m_s)?;
    let v = finite("sway velocity", step.sway_m_s)?;
    let r = finite("yaw rate", step.yaw_rate_rad_s)?;
    let p = params;
    if step.hull_collision || nearest < p.collision_range_m {
        return Ok(Terms::of(vec![Term {
            name: "collision",
            value: -p.collision_penalty,
        }]));
    }
    let velocity = -(p.surge_weight * (u - p.target_surge_m_s).powi(2)
        + p.sway_weight * v * v
        + p.yaw_rate_weight * r * r);
    let progress = finite("beacon progress", step.beacon_progress_m)?;
    let approach = (p.approach_per_m > 0.0).then_some(Term {
        name: "approach",
        value: p.approach_per_m * progress,
    });
    let proximity = (p.proximity_weight > 0.0 && p.proximity_range_m > 0.0).then(|| Term {
        name: "proximity",
        value: -p.proximity_weight * (1.0 - nearest / p.proximity_range_m).max(0.0),
    });
    Ok(Terms::of(
        vec![
            Term {
                name: "alive",
                value: p.alive_per_m * sum,
            },
            Term {
                name: "velocity",
                value: velocity,
            },
            Term {
                name: "arrival",
                value: if step.waypoint_reached {
                    p.arrival_bonus
                } else {
                    0.0
                },
            },
            Term {
                name: "impatience",
                value: -p.impatience_per_step,
            },
        ]
        .into_iter()
        .chain(approach)
        .chain(proximity)
        .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(ranges: &[f64]) -> ObstacleStep<'_> {
        ObstacleStep {
            ranges,
            max_range_m: 10.0,
            surge_m_s: 0.8,
            sway_m_s: -0.1,
            yaw_rate_rad_s: 0.2,
            waypoint_reached: false,
            hull_collision: false,
            beacon_progress_m: 0.0,
        }
    }

    #[test]
    fn hand_computed_free_step() {
        let p = ObstacleRewardParams::default();
        let t = obstacle_reward(&p, &step(&[2.0, 4.0, 10.0, f64::INFINITY, 3.0])).unwrap();
        // alive 0.002 * 29 = 0.058; velocity -(0.09 + 0.01 + 0.04) = -0.14;
        // arrival 0; impatience -0.05.
        assert!((t.get("alive").unwrap() - 0.058).abs() < 1e-12);
        assert!((t.get("velocity").unwrap() + 0.14).abs() < 1e-12);
        assert_eq!(t.get("arrival"), Some(0.0));
        assert_eq!(t.get("impatience"), Some(-0.05));
        assert!((t.total + 0.132).abs() < 1e-12, "{t:?}");
        let names: Vec<&str> = t.terms.iter().map(|t| t.name).collect();
        assert_eq!(names, ["alive", "velocity", "arrival", "impatience"]);
    }

    #[test]
    fn arrival_and_custom_weights() {
        let p = ObstacleRewardParams {
            alive_per_m: 0.0,
            target_surge_m_s: 1.0,
            surge_weight: 2.0,
            sway_weight: 0.0,
            yaw_rate_weight: 10.0,
            arrival_bonus: 5.0,
            impatience_per_step: 0.0,
            ..Default::default()
        };
        let s = ObstacleStep {
            waypoint_reached: true,
            ..step(&[5.0; 5])
        };
        let t = obstacle_reward(&p, &s).unwrap();
        // velocity -(2 * 0.04 + 10 * 0.04) = -0.48; arrival 5.
        assert!((t.total - 4.52).abs() < 1e-12, "{t:?}");
        assert!(
            t.get("approach").is_none(),
            "no approach term in the paper's reward"
        );
    }

    #[test]
    fn approach_rewards_the_range_closed() {
        let p = ObstacleRewardParams {
            approach_per_m: 2.0,
            ..Default::default()
        };
        let s = ObstacleStep {
            beacon_progress_m: 0.05,
            ..step(&[10.0; 5])
        };
        let t = obstacle_reward(&p, &s).unwrap();
        assert!((t.get("approach").unwrap() - 0.1).abs() < 1e-12, "{t:?}");
        let away = ObstacleStep {
            beacon_progress_m: -0.05,
            ..s
        };
        assert!(obstacle_reward(&p, &away).unwrap().get("approach").unwrap() < 0.0);
        let nan = ObstacleStep {
            beacon_progress_m: f64::NAN,
            ..s
        };
        assert!(obstacle_reward(&p, &nan).is_err());
    }

    #[test]
    fn proximity_costs_the_nearest_range_inside_its_radius() {
        let p = ObstacleRewardParams {
            proximity_range_m: 2.0,
            proximity_weight: 0.5,
            ..Default::default()
        };
        // Nearest 0.5 m of 2 m: -0.5 * (1 - 0.25) = -0.375.
        let t = obstacle_reward(&p, &step(&[3.0, 0.5, 10.0, 10.0, 1.0])).unwrap();
        assert!((t.get("proximity").unwrap() + 0.375).abs() < 1e-12, "{t:?}");
        let clear = obstacle_reward(&p, &step(&[2.0; 5])).unwrap();
        assert_eq!(clear.get("proximity"), Some(0.0));
        let off = ObstacleRewardParams::default();
        assert!(
            obstacle_reward(&off, &step(&[0.5; 5]))
                .unwrap()
                .get("proximity")
                .is_none(),
            "no proximity term in the paper's reward"
        );
    }

    #[test]
    fn collisions_replace_every_other_term() {
        let p = ObstacleRewardParams::default();
        for s in [
            step(&[2.0, 0.29, 5.0, 5.0, 5.0]),
            step(&[2.0, f64::NEG_INFINITY, 5.0, 5.0, 5.0]),
            ObstacleStep {
                hull_collision: true,
                waypoint_reached: true,
                ..step(&[5.0; 5])
            },
        ] {
            let t = obstacle_reward(&p, &s).unwrap();
            assert_eq!(t.terms.len(), 1);
            assert_eq!((t.terms[0].name, t.total), ("collision", -20.0));
        }
        // Exactly at the threshold is not a collision.
        let t = obstacle_reward(&p, &step(&[0.3; 5])).unwrap();
        assert!(t.get("collision").is_none());
    }

    #[test]
    fn bad_inputs_and_weights_are_named() {
        let p = ObstacleRewardParams::default();
        let err = obstacle_reward(&p, &step(&[1.0, f64::NAN])).unwrap_err();
        assert_eq!(err.to_string(), "sonar range is NaN (must be finite)");
        assert_eq!(obstacle_reward(&p, &step(&[])), Err(InputError::NoRanges));
        let s = ObstacleStep {
            surge_m_s: f64::INFINITY,
            ..step(&[1.0])
        };
        assert!(
            obstacle_reward(&p, &s)
                .unwrap_err()
                .to_string()
                .contains("surge")
        );
        let bad = ObstacleRewardParams {
            arrival_bonus: -1.0,
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "obstacle.arrival_bonus = -1: must be finite and >= 0"
        );
        p.validate().unwrap();
    }
}
