//! Recurrent PPO for the LSTM networks: the network as a rollout policy that carries
//! each environment's LSTM state, and updates by truncated backpropagation through
//! time over the rollout cut into sequences of `sequence` steps, each starting
//! from the state stored when it was sampled (zeroed where an episode starts inside
//! it), as recurrent PPO implementations do.

use crate::lstm_net::{LstmNet, LstmState};
use crate::ppo::{LossConfig, LossInputs, normalise_advantages, ppo_loss};
use crate::rollout::{Rollout, RolloutPolicy, column, rows};
use crate::update;
use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64Mcg;

/// The network (without autodiff) sampling the rollouts.
pub struct RecurrentPolicy<'a> {
    pub net: &'a LstmNet,
    pub device: &'a Device,
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("f32")
}

/// Normalised sensor rows [n * len] as the network's [n, len] input.
fn sensors(net: &LstmNet, sensor: &[f32], device: &Device) -> Tensor<2> {
    rows(sensor, net.sizes().sensor.row_len(), device)
}

fn index(ix: &[usize], device: &Device) -> Tensor<1, Int> {
    Tensor::from_data(
        TensorData::new(ix.iter().map(|&i| i as i64).collect(), [ix.len()]),
        device,
    )
}

impl RolloutPolicy for RecurrentPolicy<'_> {
    type State = LstmState;

    fn initial(&self, envs: usize) -> LstmState {
        LstmState::zeros(envs, self.net.sizes().lstm, self.device)
    }

    fn act(
        &self,
        sensor: &[f32],
        motion: &[f32],
        state: &mut LstmState,
        starts: &[bool],
    ) -> (Vec<f32>, Vec<f32>) {
        let m = self.net.sizes().motion;
        let (heads, next) = self.net.forward_sequences(
            sensors(self.net, sensor, self.device),
            rows(motion, m, self.device),
            state.clone(),
            starts,
        );
        *state = next;
        (floats(heads.mean), floats(heads.value))
    }

    fn values(
        &self,
        sensor: &[f32],
        motion: &[f32],
        state: &LstmState,
        envs: &[usize],
        starts: &[bool],
    ) -> Vec<f32> {
        let ix = index(envs, self.device);
        let picked = LstmState {
            h: state.h.clone().select(0, ix.clone()),
            c: state.c.clone().select(0, ix),
        };
        let m = self.net.sizes().motion;
        let (heads, _) = self.net.forward_sequences(
            sensors(self.net, sensor, self.device),
            rows(motion, m, self.device),
            picked,
            starts,
        );
        floats(heads.value)
    }

    fn snapshot(&self, state: &LstmState) -> Vec<Vec<f32>> {
        let [n, l] = state.h.dims();
        let (h, c) = (floats(state.h.clone()), floats(state.c.clone()));
        (0..n)
            .map(|i| [&h[i * l..(i + 1) * l], &c[i * l..(i + 1) * l]].concat())
            .collect()
    }

    fn log_std(&self) -> Vec<f32> {
        floats(self.net.log_std.val())
    }
}

/// The sequences of a rollout: (chunk k, environment i) covering rows
/// `(k * sequence + j) * envs + i` for j in 0..sequence.
fn sequences(r: &Rollout) -> Vec<(usize, usize)> {
    let chunks = r.steps / r.sequence;
    (0..chunks)
        .flat_map(|k| (0..r.envs).map(move |i| (k, i)))
        .collect()
}

/// Rows of a minibatch of sequences, step-major (row j * S + s is step j of
/// sequence s), as [`LstmNet::forward_sequences`] reads them.
fn minibatch_rows(r: &Rollout, picked: &[(usize, usize)]) -> Vec<usize> {
    (0..r.sequence)
        .flat_map(|j| {
            picked
                .iter()
                .map(move |&(k, i)| (k * r.sequence + j) * r.envs + i)
        })
        .collect()
}

/// What [`update`] needs besides the rollout.
pub struct UpdateConfig {
    pub epochs: usize,
    /// Sequences per minibatch.
    pub sequences_per_minibatch: usize,
    pub loss: LossConfig,
    pub lr: f64,
    pub max_grad_norm: f64,
    pub norm_adv: bool,
}

/// `epochs` passes of shuffled sequence minibatches over one rollout with its
/// advantages and value targets; returns the
/// network and the mean of the loss parts (policy, value, entropy, approx-KL, clip
/// fraction), or the non-finite total loss that stopped it.
pub fn update(
    mut net: LstmNet,
    optim: &mut ModuleOptimizer,
    r: &Rollout,
    (advantages, returns): (&[f32], &[f32]),
    c: &UpdateConfig,
    rng: &mut Pcg64Mcg,
    device: &Device,
) -> Result<(LstmNet, [f64; 5]), f32> {
    assert_eq!(r.steps % r.sequence, 0, "the rollout is whole sequences");
    let lstm = net.sizes().lstm;
    let mut order = sequences(r);
    let mut sums = [0.0f64; 5];
    let mut count = 0.0;
    for _ in 0..c.epochs {
        order.shuffle(rng);
        for picked in order.chunks(c.sequences_per_minibatch) {
            let ix = minibatch_rows(r, picked);
            let gather = |data: &[f32], len: usize| -> Vec<f32> {
                ix.iter()
                    .flat_map(|&row| data[row * len..(row + 1) * len].iter().copied())
                    .collect()
            };
            let one = |data: &[f32]| -> Vec<f32> { ix.iter().map(|&row| data[row]).collect() };
            let mut adv = one(advantages);
            if c.norm_adv {
                normalise_advantages(&mut adv);
            }
            let (mut h, mut cell) = (Vec::new(), Vec::new());
            for &(k, i) in picked {
                let s = &r.states[k * r.envs + i];
                h.extend_from_slice(&s[..lstm]);
                cell.extend_from_slice(&s[lstm..]);
            }
            let state = LstmState {
                h: rows(&h, lstm, device),
                c: rows(&cell, lstm, device),
            };
            let starts: Vec<bool> = ix.iter().map(|&row| r.starts[row]).collect();
            let (heads, _) = net.forward_sequences(
                sensors(&net, &gather(&r.sensor, r.sensor_len), device),
                rows(&gather(&r.motion, r.motion_len), r.motion_len, device),
                state,
                &starts,
            );
            let loss = ppo_loss(
                heads.mean,
                net.log_std.val(),
                heads.value,
                LossInputs {
                    actions: rows(&gather(&r.actions, r.actions_len), r.actions_len, device),
                    old_log_prob: column(&one(&r.log_probs), device),
                    advantages: column(&adv, device),
                    returns: column(&one(returns), device),
                    old_values: column(&one(&r.values), device),
                },
                c.loss,
            );
            let (next, parts) = update::apply(net, optim, loss, c.lr, c.max_grad_norm)?;
            net = next;
            for (s, p) in sums.iter_mut().zip(parts) {
                *s += f64::from(p);
            }
            count += 1.0;
        }
    }
    Ok((net, sums.map(|s| s / f64::max(count, 1.0))))
}
