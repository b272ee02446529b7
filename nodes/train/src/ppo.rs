//! PPO's arithmetic (paper eq. 2-4): generalised advantage estimation over a rollout,
//! and the loss: clipped surrogate, clipped value error and entropy bonus of a
//! diagonal Gaussian with a state-independent log-std.

use burn::prelude::*;

/// Advantages and value targets of one rollout stored (steps, envs) row-major.
///
/// `next_values[t]` is the value the step's return bootstraps from: V(s_{t+1}) when
/// the episode went on, V(final observation) when the time limit cut it (a truncation
/// is not terminal), 0 when it terminated. `ended[t]` says an episode ended at step t,
/// so the advantage does not flow back across it.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    ended: &[bool],
    envs: usize,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let mut adv = vec![0.0f32; n];
    let steps = n / envs;
    for e in 0..envs {
        let mut last = 0.0f32;
        for t in (0..steps).rev() {
            let i = t * envs + e;
            let delta = rewards[i] + gamma * next_values[i] - values[i];
            let carry = if ended[i] { 0.0 } else { gamma * lambda * last };
            last = delta + carry;
            adv[i] = last;
        }
    }
    let returns = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

/// A minibatch's advantages to zero mean and unit (sample) standard deviation, as
/// the authors' code does; a single advantage stays as it is.
pub fn normalise_advantages(adv: &mut [f32]) {
    if adv.len() < 2 {
        return;
    }
    let mean = adv.iter().sum::<f32>() / adv.len() as f32;
    let var = adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / (adv.len() - 1) as f32;
    let sd = var.sqrt() + 1e-8;
    adv.iter_mut().for_each(|a| *a = (*a - mean) / sd);
}

/// The loss's coefficients.
#[derive(Debug, Clone, Copy)]
pub struct LossConfig {
    pub clip: f32,
    pub value_coef: f32,
    pub entropy_coef: f32,
    /// Behaviour cloning: the policy term is the negative log-likelihood of the
    /// batch's actions instead of the clipped surrogate.
    pub cloning: bool,
}

/// A minibatch's inputs to the loss (all [N] but `actions`, [N, A]).
pub struct LossInputs {
    pub actions: Tensor<2>,
    pub old_log_prob: Tensor<1>,
    pub advantages: Tensor<1>,
    pub returns: Tensor<1>,
    pub old_values: Tensor<1>,
}

/// The loss and its parts (for the metrics).
pub struct Loss {
    pub total: Tensor<1>,
    pub policy: Tensor<1>,
    pub value: Tensor<1>,
    pub entropy: Tensor<1>,
    /// Estimate of KL(old || new): mean((ratio - 1) - log ratio).
    pub approx_kl: Tensor<1>,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: Tensor<1>,
}

const HALF_LOG_2PI: f32 = 0.918_938_5;

/// log N(a; mean, exp(log_std)^2) summed over actions: [N].
pub fn log_prob(actions: Tensor<2>, mean: Tensor<2>, log_std: Tensor<1>) -> Tensor<1> {
    let ls = log_std.unsqueeze_dim::<2>(0);
    let z = (actions - mean) / ls.clone().exp();
    (z.powi_scalar(2) * (-0.5) - ls - HALF_LOG_2PI)
        .sum_dim(1)
        .squeeze_dim(1)
}

/// Eq. 4: L = -L_clip + c1 (V - V_targ)^2 - c2 H, averaged over the minibatch, with
/// the value error clipped around the old value as in the authors' code.
pub fn ppo_loss(
    mean: Tensor<2>,
    log_std: Tensor<1>,
    value: Tensor<1>,
    inputs: LossInputs,
    c: LossConfig,
) -> Loss {
    let new_log_prob = log_prob(inputs.actions, mean, log_std.clone());
    let log_ratio = new_log_prob.clone() - inputs.old_log_prob;
    let ratio = log_ratio.clone().exp();
    let policy = if c.cloning {
        -new_log_prob.mean()
    } else {
        let adv = inputs.advantages;
        let unclipped = -adv.clone() * ratio.clone();
        let clipped = -adv * ratio.clone().clamp(1.0 - c.clip, 1.0 + c.clip);
        unclipped.max_pair(clipped).mean()
    };
    let v_clipped =
        inputs.old_values.clone() + (value.clone() - inputs.old_values).clamp(-c.clip, c.clip);
    let err = (value - inputs.returns.clone()).powi_scalar(2);
    let err_clipped = (v_clipped - inputs.returns).powi_scalar(2);
    let value_loss = err.max_pair(err_clipped).mean() * 0.5;
    let entropy = (log_std + (0.5 + HALF_LOG_2PI)).sum();
    let total =
        policy.clone() + value_loss.clone() * c.value_coef - entropy.clone() * c.entropy_coef;
    let approx_kl = ((ratio.clone() - 1.0) - log_ratio).mean().detach();
    let clip_fraction = (ratio - 1.0)
        .abs()
        .greater_elem(c.clip)
        .float()
        .mean()
        .detach();
    Loss {
        total,
        policy: policy.detach(),
        value: value_loss.detach(),
        entropy: entropy.detach(),
        approx_kl,
        clip_fraction,
    }
}

/// The scalar of a one-element tensor.
pub fn scalar(t: Tensor<1>) -> f32 {
    t.into_scalar::<f32>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_by_hand() {
        // One env, three steps; the episode terminates after step 1, and step 2
        // bootstraps from V(s_3) = 0.5.
        let rewards = [1.0, 2.0, 0.5];
        let values = [0.2, 0.4, 0.3];
        let next_values = [0.4, 0.0, 0.5];
        let ended = [false, true, false];
        let (g, l) = (0.9f32, 0.8f32);
        let (adv, ret) = gae(&rewards, &values, &next_values, &ended, 1, g, l);
        let d2 = 0.5 + g * 0.5 - 0.3;
        let d1 = 2.0 - 0.4;
        let d0 = 1.0 + g * 0.4 - 0.2;
        let want = [d0 + g * l * d1, d1, d2];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-6, "{adv:?} vs {want:?}");
        }
        assert!((ret[0] - (want[0] + 0.2)).abs() < 1e-6);
        // Two envs interleaved give each its own column.
        let r2 = [1.0, 0.0, 2.0, 0.0, 0.5, 0.0];
        let v2 = [0.2, 0.0, 0.4, 0.0, 0.3, 0.0];
        let n2 = [0.4, 0.0, 0.0, 0.0, 0.5, 0.0];
        let e2 = [false, false, true, false, false, false];
        let (adv2, _) = gae(&r2, &v2, &n2, &e2, 2, g, l);
        assert_eq!([adv2[0], adv2[2], adv2[4]], [adv[0], adv[1], adv[2]]);
        assert_eq!([adv2[1], adv2[3], adv2[5]], [0.0; 3]);
    }

    fn t1(v: &[f32], d: &Device) -> Tensor<1> {
        Tensor::from_data(TensorData::new(v.to_vec(), [v.len()]), d)
    }

    #[test]
    fn loss_by_hand() {
        let d = Device::flex();
        let c = LossConfig {
            clip: 0.2,
            value_coef: 0.5,
            entropy_coef: 0.01,
            cloning: false,
        };
        // One action, two samples, std 1: log N(a; m, 1) = -(a-m)^2/2 - ln sqrt(2 pi).
        let mean = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 1.0], [2, 1]), &d);
        let actions = Tensor::<2>::from_data(TensorData::new(vec![0.5f32, 1.0], [2, 1]), &d);
        let new_lp = [-0.125 - HALF_LOG_2PI, -HALF_LOG_2PI];
        // Old log-probs chosen for ratios 1.5 (clipped to 1.2) and 0.9.
        let ratios = [1.5f32, 0.9];
        let old_lp: Vec<f32> = new_lp.iter().zip(ratios).map(|(l, r)| l - r.ln()).collect();
        let adv = [1.0f32, -2.0];
        let old_v = [0.0f32, 1.0];
        let value = [0.5f32, 0.5];
        let ret = [1.0f32, 2.0];
        let loss_of = |c: LossConfig| {
            ppo_loss(
                mean.clone(),
                t1(&[0.0], &d),
                t1(&value, &d),
                LossInputs {
                    actions: actions.clone(),
                    old_log_prob: t1(&old_lp, &d),
                    advantages: t1(&adv, &d),
                    returns: t1(&ret, &d),
                    old_values: t1(&old_v, &d),
                },
                c,
            )
        };
        let loss = loss_of(c);
        // Policy: sample 0 max(-1.5, -1.2) = -1.2; sample 1 max(1.8, 2*0.9=1.8) = 1.8.
        let policy = (-1.2 + 1.8) / 2.0;
        // Value: sample 0 v clipped to 0.2: max(0.25, 0.64) = 0.64; sample 1 clipped to
        // 0.8: max(2.25, 1.44) = 2.25.
        let value_loss = 0.5 * (0.64 + 2.25) / 2.0;
        let entropy = 0.5 + HALF_LOG_2PI;
        let total = policy + 0.5 * value_loss - 0.01 * entropy;
        let close = |a: f32, b: f32| assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        close(scalar(loss.policy), policy);
        close(scalar(loss.value), value_loss);
        close(scalar(loss.entropy), entropy);
        close(scalar(loss.total), total);
        close(scalar(loss.clip_fraction), 0.5);
        let kl = ((1.5f32 - 1.0) - 1.5f32.ln() + (0.9 - 1.0) - 0.9f32.ln()) / 2.0;
        close(scalar(loss.approx_kl), kl);
        // Behaviour cloning: the mean negative log-likelihood of the actions, with the
        // same value and entropy terms.
        let cloned = loss_of(LossConfig { cloning: true, ..c });
        let nll = -(new_lp[0] + new_lp[1]) / 2.0;
        close(scalar(cloned.policy), nll);
        close(
            scalar(cloned.total),
            nll + 0.5 * value_loss - 0.01 * entropy,
        );
    }
}
