//! Running mean and variance of the observations (the authors' code normalised with
//! them), updated from every batch of observations and exported with the model as
//! the contract's `auv.normalization`; applied with the policy crate's own
//! `normalize`, so training and the vehicle normalise identically.

use auv_policy::contract::Stats;
use serde::{Deserialize, Serialize};

/// Per-element running mean and variance (parallel Welford update). Elements marked
/// `fixed` pass through unnormalised (mean 0, std 1 in the exported statistics): a
/// one-hot code or the cos/sin of the heading are already at unit scale, and the
/// running statistics of a rarely-set one-hot element would blow it up to the clip
/// the first times it is set, then drift as it becomes common.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
    pub fixed: Vec<bool>,
    /// Statistics taken from a model: updates leave them as they are.
    #[serde(default)]
    pub frozen: bool,
}

impl RunningStats {
    /// Mean 0, variance 1 and a tiny prior count, as gym's RunningMeanStd.
    pub fn new(len: usize) -> RunningStats {
        RunningStats {
            mean: vec![0.0; len],
            var: vec![1.0; len],
            count: 1e-4,
            fixed: vec![false; len],
            frozen: false,
        }
    }

    /// A model's statistics, kept as they are: [`RunningStats::stats`] gives them back.
    pub fn frozen(stats: &Stats) -> RunningStats {
        let len = stats.mean.len();
        RunningStats {
            mean: stats.mean.iter().map(|&m| f64::from(m)).collect(),
            var: stats
                .std
                .iter()
                .map(|&s| f64::from(s).powi(2) - 1e-8)
                .collect(),
            count: 1.0,
            fixed: vec![false; len],
            frozen: true,
        }
    }

    /// As [`RunningStats::new`], with elements `from..` passed through.
    pub fn fixed_from(len: usize, from: usize) -> RunningStats {
        let mut s = RunningStats::new(len);
        s.fixed.iter_mut().skip(from).for_each(|f| *f = true);
        s
    }

    pub fn len(&self) -> usize {
        self.mean.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// No observations yet and no prior: the moments of what is folded in next, exactly
    /// (what a rollout worker sends the learner, [`RunningStats::merge`]).
    pub fn empty(len: usize) -> RunningStats {
        RunningStats {
            mean: vec![0.0; len],
            var: vec![0.0; len],
            count: 0.0,
            fixed: vec![false; len],
            frozen: false,
        }
    }

    /// Folds in a batch of rows, each `len()` long, stored one after another.
    pub fn update(&mut self, rows: &[f32]) {
        let n = self.len();
        if n == 0 || rows.is_empty() || self.frozen {
            return;
        }
        let k = (rows.len() / n) as f64;
        let (mut means, mut vars) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for j in 0..n {
            let col = rows.iter().skip(j).step_by(n).map(|&v| f64::from(v));
            let mean_b = col.clone().sum::<f64>() / k;
            means.push(mean_b);
            vars.push(col.map(|v| (v - mean_b).powi(2)).sum::<f64>() / k);
        }
        self.merge(k, &means, &vars);
    }

    /// Folds in `k` observations of per-element mean `mean_b` and variance `var_b`
    /// (parallel Welford; [`RunningStats::update`] computes the same in one step).
    pub fn merge(&mut self, k: f64, mean_b: &[f64], var_b: &[f64]) {
        if self.frozen || k <= 0.0 {
            return;
        }
        let total = self.count + k;
        for j in 0..self.len() {
            let delta = mean_b[j] - self.mean[j];
            let m2 =
                self.var[j] * self.count + var_b[j] * k + delta * delta * self.count * k / total;
            self.mean[j] += delta * k / total;
            self.var[j] = m2 / total;
        }
        self.count = total;
    }

    /// The contract's statistics: mean and sqrt(var + 1e-8), or 0 and 1 for a fixed
    /// element.
    pub fn stats(&self) -> Stats {
        let pick = |j: usize, v: f64, fixed: f64| if self.fixed[j] { fixed } else { v };
        Stats {
            mean: (0..self.len())
                .map(|j| pick(j, self.mean[j], 0.0) as f32)
                .collect(),
            std: (0..self.len())
                .map(|j| pick(j, (self.var[j] + 1e-8).sqrt(), 1.0) as f32)
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_fold_to_the_whole_sample_moments() {
        let data: Vec<f32> = (0..40).map(|i| ((i * 7) % 11) as f32 * 0.5).collect();
        let mut s = RunningStats::new(2);
        s.update(&data[..16]);
        s.update(&data[16..]);
        for j in 0..2 {
            let col: Vec<f64> = data
                .iter()
                .skip(j)
                .step_by(2)
                .map(|&v| f64::from(v))
                .collect();
            let m = col.iter().sum::<f64>() / col.len() as f64;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / col.len() as f64;
            // The prior (count 1e-4 at mean 0, var 1) shifts them by about 1e-5.
            assert!((s.mean[j] - m).abs() < 1e-4, "{} vs {m}", s.mean[j]);
            assert!((s.var[j] - v).abs() < 1e-4, "{} vs {v}", s.var[j]);
        }
        assert_eq!(s.stats().mean.len(), 2);
        let mut f = RunningStats::fixed_from(2, 1);
        f.update(&data);
        let st = f.stats();
        assert!((st.mean[0] - s.stats().mean[0]).abs() < 1e-6);
        assert_eq!((st.mean[1], st.std[1]), (0.0, 1.0));
    }
}

/// Reward scaling as the authors' VecNormalize did it: each reward divided by the
/// running standard deviation of the discounted return (no mean subtracted, so the
/// sign of every term is kept), clipped to +/- `clip`. Keeps the value targets near
/// unit scale whatever the reward weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardScale {
    stats: RunningStats,
    /// Discounted return of each environment's current episode.
    returns: Vec<f64>,
    gamma: f64,
    clip: f64,
}

impl RewardScale {
    pub fn new(envs: usize, gamma: f64, clip: f64) -> RewardScale {
        RewardScale {
            stats: RunningStats::new(1),
            returns: vec![0.0; envs],
            gamma,
            clip,
        }
    }

    /// Folds one step's rewards of all environments into the statistics, then scales
    /// them in place; `ended[i]` restarts environment i's return.
    pub fn apply(&mut self, rewards: &mut [f32], ended: &[bool]) {
        let rows: Vec<f32> = self
            .returns
            .iter_mut()
            .zip(rewards.iter())
            .map(|(g, &r)| {
                *g = *g * self.gamma + f64::from(r);
                *g as f32
            })
            .collect();
        self.stats.update(&rows);
        let sd = (self.stats.var[0] + 1e-8).sqrt();
        for ((r, g), &e) in rewards.iter_mut().zip(&mut self.returns).zip(ended) {
            *r = (f64::from(*r) / sd).clamp(-self.clip, self.clip) as f32;
            if e {
                *g = 0.0;
            }
        }
    }
}
