//! One PPO minibatch step (forward, loss, backward, global gradient-norm clip, Adam):
//! what the trainer runs and its benchmark times.

use crate::net::ObstacleNet;
use crate::ppo::{Loss, LossConfig, LossInputs, ppo_loss, scalar};
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;

/// Collects the squared norms of the gradients, then scales them to a global norm.
struct GradNorm<'a> {
    grads: &'a mut GradientsParams,
    sum_sq: f64,
    scale: Option<f32>,
}

impl ModuleVisitor for GradNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        match self.scale {
            None => {
                if let Some(g) = self.grads.get::<D>(param.id) {
                    self.sum_sq += f64::from(g.powi_scalar(2).sum().into_scalar::<f32>());
                }
            }
            Some(s) => {
                if let Some(g) = self.grads.remove::<D>(param.id) {
                    self.grads.register(param.id, g * s);
                }
            }
        }
    }
}

/// Scales `grads` so their global L2 norm is at most `max` (burn's own
/// `GradientClipping::Norm` clips each tensor on its own); returns the norm before.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max: f64) -> f64 {
    let mut v = GradNorm {
        grads,
        sum_sq: 0.0,
        scale: None,
    };
    module.visit(&mut v);
    let norm = v.sum_sq.sqrt();
    if norm > max {
        v.scale = Some((max / (norm + 1e-6)) as f32);
        module.visit(&mut v);
    }
    norm
}

/// One minibatch of normalised inputs and the loss's targets.
pub struct Minibatch {
    pub sensor: Tensor<2>,
    pub motion: Tensor<2>,
    pub loss: LossInputs,
}

/// One optimiser step on a minibatch; returns the updated network and the loss's
/// policy, value, entropy, approx-KL and clip-fraction parts, or the total loss when
/// it is not finite (nothing is updated then).
pub fn step(
    net: ObstacleNet,
    optim: &mut ModuleOptimizer,
    batch: Minibatch,
    c: LossConfig,
    lr: f64,
    max_grad_norm: f64,
) -> Result<(ObstacleNet, [f32; 5]), f32> {
    let heads = net.forward(batch.sensor, batch.motion);
    let loss = ppo_loss(heads.mean, net.log_std.val(), heads.value, batch.loss, c);
    apply(net, optim, loss, lr, max_grad_norm)
}

/// Backpropagates a loss through `net`, clips the gradients to a global norm and
/// takes one Adam step (the part every network's minibatch step shares).
pub fn apply<M: Module>(
    net: M,
    optim: &mut ModuleOptimizer,
    loss: Loss,
    lr: f64,
    max_grad_norm: f64,
) -> Result<(M, [f32; 5]), f32> {
    let grads = loss.total.clone().backward();
    let total = scalar(loss.total);
    if !total.is_finite() {
        return Err(total);
    }
    let mut grads = GradientsParams::from_grads(grads, &net);
    clip_global_norm(&net, &mut grads, max_grad_norm);
    let net = optim.step(lr, net, grads);
    let parts = [
        loss.policy,
        loss.value,
        loss.entropy,
        loss.approx_kl,
        loss.clip_fraction,
    ]
    .map(scalar);
    Ok((net, parts))
}
