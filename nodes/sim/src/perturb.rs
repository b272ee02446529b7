//! Vehicle parameter randomisation: each episode flies a vehicle whose added mass,
//! damping and thrusters are scaled by factors drawn from its seed, so a policy
//! trained or evaluated on it meets a hull it was not tuned to (a payload, fouling,
//! a worn propeller). Mass and buoyancy are left as they are, so the trim is kept.

use crate::SimError;
use crate::vehicle::Vehicle;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// The `vehicle_randomization` section of a scenario: each factor is drawn uniformly
/// from [1 - f, 1 + f] per episode; 0 (the default) leaves that part as it is.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleRandomization {
    /// Added mass, one factor per degree of freedom.
    pub added_mass_fraction: f64,
    /// Linear and quadratic damping, one factor per degree of freedom (both terms).
    pub damping_fraction: f64,
    /// Thrust coefficient, one factor per thruster.
    pub thrust_fraction: f64,
    /// Propeller time constant, one factor per thruster.
    pub time_constant_fraction: f64,
}

impl VehicleRandomization {
    pub fn validate(&self) -> Result<(), String> {
        let fractions = [
            ("added_mass_fraction", self.added_mass_fraction),
            ("damping_fraction", self.damping_fraction),
            ("thrust_fraction", self.thrust_fraction),
            ("time_constant_fraction", self.time_constant_fraction),
        ];
        for (name, f) in fractions {
            if !(f.is_finite() && (0.0..1.0).contains(&f)) {
                return Err(format!(
                    "vehicle_randomization.{name}: must be in [0, 1), got {f}"
                ));
            }
        }
        Ok(())
    }

    /// Whether any part is randomised.
    pub fn is_active(&self) -> bool {
        *self != VehicleRandomization::default()
    }

    /// `vehicle` with this episode's factors drawn from `seed`.
    pub fn apply(&self, vehicle: &Vehicle, seed: u64) -> Result<Vehicle, SimError> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut factor = |f: f64| match f > 0.0 {
            true => rng.random_range(1.0 - f..=1.0 + f),
            false => 1.0,
        };
        let mut v = vehicle.clone();
        for i in 0..6 {
            v.m_a[(i, i)] *= factor(self.added_mass_fraction);
        }
        for i in 0..6 {
            let d = factor(self.damping_fraction);
            v.d_lin[i] *= d;
            v.d_quad[i] *= d;
        }
        for t in &mut v.thrusters {
            t.thrust_coefficient *= factor(self.thrust_fraction);
            t.time_constant_s *= factor(self.time_constant_fraction);
        }
        v.m_inv = (v.m_rb + v.m_a)
            .try_inverse()
            .ok_or_else(|| SimError::Vehicle("randomised M_RB + M_A is singular".into()))?;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn girona() -> Vehicle {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicles/girona500.yaml");
        Vehicle::load(&path).unwrap()
    }

    #[test]
    fn factors_stay_in_range_follow_the_seed_and_keep_the_trim() {
        let v = girona();
        let r = VehicleRandomization {
            added_mass_fraction: 0.2,
            damping_fraction: 0.3,
            thrust_fraction: 0.1,
            time_constant_fraction: 0.5,
        };
        let a = r.apply(&v, 7).unwrap();
        assert_eq!(
            a.m_inv,
            r.apply(&v, 7).unwrap().m_inv,
            "same seed, same vehicle"
        );
        assert_ne!(
            a.d_lin,
            r.apply(&v, 8).unwrap().d_lin,
            "another seed, another vehicle"
        );
        for i in 0..6 {
            let ratio = a.d_lin[i] / v.d_lin[i];
            if v.d_lin[i] > 0.0 {
                assert!((0.7..=1.3).contains(&ratio), "damping {i}: {ratio}");
            }
            if v.d_quad[i] > 0.0 && v.d_lin[i] > 0.0 {
                assert!(
                    (a.d_quad[i] / v.d_quad[i] - ratio).abs() < 1e-12,
                    "one factor per axis"
                );
            }
        }
        for (t, t0) in a.thrusters.iter().zip(&v.thrusters) {
            assert!((0.9..=1.1).contains(&(t.thrust_coefficient / t0.thrust_coefficient)));
            assert!((0.5..=1.5).contains(&(t.time_constant_s / t0.time_constant_s)));
        }
        assert_eq!((a.weight_n, a.buoyancy_n), (v.weight_n, v.buoyancy_n));
        let m = a.m_rb + a.m_a;
        assert!((m * a.m_inv - nalgebra::Matrix6::identity()).abs().max() < 1e-9);
    }

    #[test]
    fn each_episode_of_the_simulator_flies_its_own_vehicle() {
        use crate::{Command, Scenario, Simulator};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = Scenario::load(&root.join("scenarios/maze_simple.yaml")).unwrap();
        let fly = |damping_fraction: f64, seed: u64| {
            let mut scenario = base.clone();
            scenario.spec.vehicle_randomization = VehicleRandomization {
                damping_fraction,
                ..Default::default()
            };
            let (mut sim, _) = Simulator::new(scenario, seed).unwrap();
            for _ in 0..50 {
                sim.step(Command::Setpoints(&[1.0, 0.6, 0.0, 0.0, 0.0]))
                    .unwrap();
            }
            sim.position_enu()
        };
        let plain = fly(0.0, 11);
        let a = fly(0.3, 11);
        assert_eq!(a, fly(0.3, 11), "the seed decides the vehicle");
        assert!(
            (a - plain).norm() > 0.01,
            "randomised damping changes the path"
        );
        let b = fly(0.3, 12) - fly(0.0, 12);
        assert!(
            ((a - plain) - b).norm() > 1e-3,
            "another episode, another vehicle"
        );
    }

    #[test]
    fn nothing_randomised_is_the_vehicle_itself_and_bad_fractions_are_named() {
        let v = girona();
        let none = VehicleRandomization::default();
        assert!(!none.is_active());
        assert_eq!(none.apply(&v, 3).unwrap().m_inv, v.m_inv);
        let bad = VehicleRandomization {
            damping_fraction: 1.5,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("damping_fraction"));
        let nan = VehicleRandomization {
            thrust_fraction: f64::NAN,
            ..Default::default()
        };
        assert!(nan.validate().unwrap_err().contains("thrust_fraction"));
    }
}
