//! Ocean current: a mean plus a bounded random walk, seeded, constant in the world
//! frame between updates. The walk moves the horizontal components only; the vertical
//! component stays at its mean.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::Deserialize;

/// The `current` section of a scenario.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CurrentSpec {
    /// Mean current in world ENU, m/s.
    pub mean_m_s: [f64; 3],
    /// Random-walk intensity: standard deviation after 1 s, m/s per sqrt(s).
    pub random_walk_m_s_per_sqrt_s: f64,
    /// Largest departure of each horizontal component from its mean, m/s.
    pub bound_m_s: f64,
}

impl Default for CurrentSpec {
    fn default() -> Self {
        CurrentSpec {
            mean_m_s: [0.0; 3],
            random_walk_m_s_per_sqrt_s: 0.0,
            bound_m_s: 0.0,
        }
    }
}

impl CurrentSpec {
    pub fn validate(&self) -> Result<(), String> {
        let ok = self.mean_m_s.iter().all(|v| v.is_finite())
            && self.random_walk_m_s_per_sqrt_s.is_finite()
            && self.random_walk_m_s_per_sqrt_s >= 0.0
            && self.bound_m_s.is_finite()
            && self.bound_m_s >= 0.0;
        ok.then_some(())
            .ok_or_else(|| "current: mean finite, random walk and bound >= 0".to_owned())
    }
}

/// The current as the simulator advances it.
#[derive(Debug, Clone)]
pub struct OceanCurrent {
    mean_ned: Vector3<f64>,
    value_ned: Vector3<f64>,
    sigma: f64,
    bound: f64,
    rng: Pcg64Mcg,
}

impl OceanCurrent {
    pub fn new(spec: &CurrentSpec, seed: u64) -> OceanCurrent {
        let mean_ned = crate::frames::swap_enu_ned(&Vector3::from(spec.mean_m_s));
        OceanCurrent {
            mean_ned,
            value_ned: mean_ned,
            sigma: spec.random_walk_m_s_per_sqrt_s,
            bound: spec.bound_m_s,
            rng: Pcg64Mcg::seed_from_u64(seed),
        }
    }

    /// The current now, world NED, m/s.
    pub fn ned(&self) -> Vector3<f64> {
        self.value_ned
    }

    /// Advances the walk by `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        if self.sigma == 0.0 {
            return;
        }
        let scale = self.sigma * dt.sqrt();
        for i in 0..2 {
            let step: f64 = StandardNormal.sample(&mut self.rng);
            let lo = self.mean_ned[i] - self.bound;
            let hi = self.mean_ned[i] + self.bound;
            self.value_ned[i] = (self.value_ned[i] + scale * step).clamp(lo, hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> CurrentSpec {
        CurrentSpec {
            mean_m_s: [0.2, -0.1, 0.0],
            random_walk_m_s_per_sqrt_s: 0.05,
            bound_m_s: 0.1,
        }
    }

    #[test]
    fn walk_is_seeded_and_bounded() {
        let (mut a, mut b) = (OceanCurrent::new(&spec(), 7), OceanCurrent::new(&spec(), 7));
        let mut c = OceanCurrent::new(&spec(), 8);
        let mut differs = false;
        for _ in 0..10_000 {
            a.advance(0.1);
            b.advance(0.1);
            c.advance(0.1);
            assert_eq!(a.ned(), b.ned());
            differs |= a.ned() != c.ned();
            // ENU mean (0.2 east, -0.1 north) is NED (-0.1, 0.2).
            assert!((a.ned().x + 0.1).abs() <= 0.1 + 1e-12);
            assert!((a.ned().y - 0.2).abs() <= 0.1 + 1e-12);
            assert_eq!(a.ned().z, 0.0);
        }
        assert!(differs);
    }

    #[test]
    fn no_walk_keeps_the_mean() {
        let mut s = spec();
        s.random_walk_m_s_per_sqrt_s = 0.0;
        let mut a = OceanCurrent::new(&s, 1);
        a.advance(1.0);
        assert_eq!(a.ned(), Vector3::new(-0.1, 0.2, 0.0));
    }
}
