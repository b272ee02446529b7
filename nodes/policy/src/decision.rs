//! From the model's Gaussian to thruster setpoints: the mean (deterministic) or a
//! seeded sample (stochastic), its log-probability, and the model's action mapping.

use crate::contract::{ActionMeta, THRUSTERS};
use crate::model::Outputs;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

/// Mean or sampled actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Deterministic,
    Stochastic,
}

/// The model produced something no thruster may be given.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("model output {what} is not finite: {values:?}")]
pub struct OutputError {
    pub what: &'static str,
    pub values: Vec<f32>,
}

/// One decision.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Action in the model's output space (before mapping).
    pub action: Vec<f32>,
    /// Log-probability of `action` under the policy (0 in deterministic mode).
    pub log_prob: f32,
    pub value: f32,
    /// Thruster setpoints in [-1, 1].
    pub setpoints: [f64; THRUSTERS],
}

/// Draws actions: seeded, so a run repeats exactly.
#[derive(Debug, Clone)]
pub struct Sampler {
    mode: Mode,
    rng: rand_pcg::Pcg64Mcg,
}

impl Sampler {
    pub fn new(mode: Mode, seed: u64) -> Sampler {
        Sampler {
            mode,
            rng: rand_pcg::Pcg64Mcg::seed_from_u64(seed),
        }
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The decision for the model's outputs, mapped with `mapping`.
    pub fn decide(&mut self, out: &Outputs, mapping: &ActionMeta) -> Result<Decision, OutputError> {
        let check = |what, v: &[f32]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(OutputError {
                    what,
                    values: v.to_vec(),
                })
            }
        };
        check("action_mean", &out.action_mean)?;
        check("action_log_std", &out.action_log_std)?;
        check("value", &[out.value])?;
        let (action, log_prob) = match self.mode {
            Mode::Deterministic => (out.action_mean.clone(), 0.0),
            Mode::Stochastic => {
                let a: Vec<f32> = out
                    .action_mean
                    .iter()
                    .zip(&out.action_log_std)
                    .map(|(&m, &ls)| {
                        let z: f32 = StandardNormal.sample(&mut self.rng);
                        m + ls.exp() * z
                    })
                    .collect();
                let lp = gaussian_log_prob(&a, &out.action_mean, &out.action_log_std);
                (a, lp)
            }
        };
        Ok(Decision {
            setpoints: setpoints(mapping, &action),
            action,
            log_prob,
            value: out.value,
        })
    }
}

/// log N(a; mean, diag(exp(log_std))^2), summed over the action's elements.
pub fn gaussian_log_prob(a: &[f32], mean: &[f32], log_std: &[f32]) -> f32 {
    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    a.iter()
        .zip(mean)
        .zip(log_std)
        .map(|((&a, &m), &ls)| {
            let z = (a - m) / ls.exp();
            -0.5 * z * z - ls - half_log_2pi
        })
        .sum()
}

/// Setpoint i = clip(sum_j thrusters[i][j] action_j, -1, 1).
pub fn setpoints(mapping: &ActionMeta, action: &[f32]) -> [f64; THRUSTERS] {
    let mut out = [0.0; THRUSTERS];
    for (o, row) in out.iter_mut().zip(&mapping.thrusters) {
        let v: f64 = row.iter().zip(action).map(|(w, &a)| w * f64::from(a)).sum();
        *o = v.clamp(-1.0, 1.0);
    }
    out
}

/// The action whose mapping comes nearest to `setpoints` (least squares: the normal
/// equations of the thruster matrix), for learning from commands a policy did not
/// make (teleop, another controller). Exact for setpoints the mapping can produce
/// unclipped; `None` when the mapping leaves an action without effect (singular).
pub fn action_for(mapping: &ActionMeta, setpoints: &[f64]) -> Option<Vec<f32>> {
    let a = mapping.names.len();
    // [T^T T | T^T s], solved by Gauss-Jordan with partial pivoting.
    let mut m = vec![vec![0.0f64; a + 1]; a];
    for (row, &s) in mapping.thrusters.iter().zip(setpoints) {
        for i in 0..a {
            for j in 0..a {
                m[i][j] += row[i] * row[j];
            }
            m[i][a] += row[i] * s;
        }
    }
    for c in 0..a {
        let p = (c..a).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if m[p][c].abs() < 1e-12 {
            return None;
        }
        m.swap(c, p);
        let pivot = m[c].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                    *x -= f * p;
                }
            }
        }
    }
    Some((0..a).map(|i| (m[i][a] / m[i][i]) as f32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mapping() -> ActionMeta {
        ActionMeta {
            names: vec!["surge".into(), "yaw".into()],
            thrusters: vec![
                vec![0.5, -0.5],
                vec![0.5, 0.5],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
            ],
        }
    }

    fn outputs() -> Outputs {
        Outputs {
            action_mean: vec![0.8, -0.4],
            action_log_std: vec![-1.0, -2.0],
            value: 1.5,
        }
    }

    #[test]
    fn deterministic_maps_the_mean_and_clips() {
        let mut s = Sampler::new(Mode::Deterministic, 0);
        let d = s.decide(&outputs(), &mapping()).unwrap();
        assert_eq!(d.action, [0.8, -0.4]);
        assert_eq!(d.log_prob, 0.0);
        assert_eq!(d.value, 1.5);
        let expect = [0.6, 0.2, 0.0, 0.0, 0.0];
        for (a, b) in d.setpoints.iter().zip(expect) {
            assert!((a - b).abs() < 1e-6, "{:?}", d.setpoints);
        }
        let big = Outputs {
            action_mean: vec![4.0, 0.0],
            ..outputs()
        };
        assert_eq!(
            s.decide(&big, &mapping()).unwrap().setpoints[..2],
            [1.0, 1.0]
        );
    }

    #[test]
    fn stochastic_is_seeded_and_its_log_prob_is_the_gaussians() {
        let draw = |seed| {
            Sampler::new(Mode::Stochastic, seed)
                .decide(&outputs(), &mapping())
                .unwrap()
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3).action, draw(4).action);
        let d = draw(3);
        // By hand for the sampled action.
        let o = outputs();
        let mut lp = 0.0;
        for i in 0..2 {
            let s = o.action_log_std[i].exp();
            let z = (d.action[i] - o.action_mean[i]) / s;
            lp += -0.5 * z * z - s.ln() - 0.5 * (2.0 * std::f32::consts::PI).ln();
        }
        assert!((d.log_prob - lp).abs() < 1e-5);
        // The density peaks at the mean: log N(m; m, s) = -log s - log sqrt(2 pi).
        let at_mean = gaussian_log_prob(&[0.0], &[0.0], &[0.0]);
        assert!((at_mean + 0.918_938_5).abs() < 1e-6);
    }

    #[test]
    fn the_least_squares_action_maps_back_to_the_setpoints() {
        let m = mapping();
        let s = setpoints(&m, &[0.8, -0.4]);
        let a = action_for(&m, &s).unwrap();
        assert!(
            (a[0] - 0.8).abs() < 1e-6 && (a[1] + 0.4).abs() < 1e-6,
            "{a:?}"
        );
        // Clipped setpoints give the action of the clipped ones.
        let a = action_for(&m, &setpoints(&m, &[4.0, 0.0])).unwrap();
        assert!((a[0] - 2.0).abs() < 1e-6 && a[1].abs() < 1e-6, "{a:?}");
        let dead = ActionMeta {
            names: vec!["surge".into(), "heave".into()],
            thrusters: vec![vec![1.0, 0.0]; 5],
        };
        assert_eq!(action_for(&dead, &[0.5; 5]), None);
    }

    #[test]
    fn non_finite_outputs_are_refused() {
        let bad = Outputs {
            action_mean: vec![f32::NAN, 0.0],
            ..outputs()
        };
        let err = Sampler::new(Mode::Deterministic, 0)
            .decide(&bad, &mapping())
            .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("model output action_mean is not finite")
        );
    }
}
