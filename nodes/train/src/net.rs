//! The obstacle task's actor-critic (paper Fig. 2): a sensor encoder and a motion
//! encoder, concatenated and shared by the policy head (Gaussian mean with a
//! state-independent log-std) and the value head. Weights are initialised from our own
//! seeded generator (orthogonal, as CleanRL does), so a seed gives one network.

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

/// Input and layer sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MlpSizes {
    pub sensor: usize,
    pub motion: usize,
    pub hidden: usize,
    pub actions: usize,
}

/// The obstacle actor-critic.
#[derive(Module, Debug)]
pub struct ObstacleNet {
    pub sensor_encoder: Linear,
    pub motion_encoder: Linear,
    pub policy_hidden: Linear,
    pub policy_mean: Linear,
    pub value_hidden: Linear,
    pub value_out: Linear,
    pub log_std: Param<Tensor<1>>,
}

/// What one forward pass gives.
pub struct Heads {
    /// [N, A]
    pub mean: Tensor<2>,
    /// [N]
    pub value: Tensor<1>,
}

/// A [rows, cols] matrix with orthonormal rows or columns (whichever are fewer),
/// scaled by `gain`, row-major: Gram-Schmidt on a Gaussian matrix.
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Pcg64Mcg) -> Vec<f64> {
    let (long, short) = (rows.max(cols), rows.min(cols));
    // `short` vectors of length `long`, orthonormalised in turn.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(short);
    while q.len() < short {
        let mut v: Vec<f64> = (0..long).map(|_| StandardNormal.sample(rng)).collect();
        for u in &q {
            let d: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
        }
        let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if n > 1e-6 {
            v.iter_mut().for_each(|a| *a /= n);
            q.push(v);
        }
    }
    let mut m = vec![0.0; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            // rows >= cols: column c is q[c]; else row r is q[r].
            let v = if rows >= cols { q[c][r] } else { q[r][c] };
            m[r * cols + c] = gain * v;
        }
    }
    m
}

/// A linear layer y = x W + b with W [input, output] orthogonal (gain) and b = 0.
fn linear(input: usize, output: usize, gain: f64, rng: &mut Pcg64Mcg, device: &Device) -> Linear {
    // PyTorch's orthogonal_ acts on [output, input]; burn stores the transpose.
    let w = orthogonal(output, input, gain, rng);
    let mut t = vec![0.0f32; input * output];
    for o in 0..output {
        for i in 0..input {
            t[i * output + o] = w[o * input + i] as f32;
        }
    }
    Linear {
        weight: Param::from_tensor(Tensor::from_data(
            TensorData::new(t, [input, output]),
            device,
        )),
        bias: Some(Param::from_tensor(Tensor::zeros([output], device))),
    }
}

/// A state-independent log standard deviation of `value` for `actions` actions.
pub(crate) fn log_std(actions: usize, value: f64, device: &Device) -> Param<Tensor<1>> {
    Param::from_tensor(Tensor::full([actions], value, device))
}

impl ObstacleNet {
    /// A new network, seeded: hidden layers gain sqrt(2), the mean head 0.01 (actions
    /// start near 0), the value head 1.
    pub fn new(sizes: MlpSizes, init_log_std: f64, seed: u64, device: &Device) -> ObstacleNet {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let h = sizes.hidden;
        let g = std::f64::consts::SQRT_2;
        ObstacleNet {
            sensor_encoder: linear(sizes.sensor, h, g, &mut rng, device),
            motion_encoder: linear(sizes.motion, h, g, &mut rng, device),
            policy_hidden: linear(2 * h, h, g, &mut rng, device),
            policy_mean: linear(h, sizes.actions, 0.01, &mut rng, device),
            value_hidden: linear(2 * h, h, g, &mut rng, device),
            value_out: linear(h, 1, 1.0, &mut rng, device),
            log_std: log_std(sizes.actions, init_log_std, device),
        }
    }

    /// Starts the Gaussian's log standard deviation afresh at `value` for every action.
    pub fn reset_log_std(&mut self, value: f64, device: &Device) {
        self.log_std = log_std(self.log_std.dims()[0], value, device);
    }

    pub fn sizes(&self) -> MlpSizes {
        let [sensor, hidden] = self.sensor_encoder.weight.dims();
        let [motion, _] = self.motion_encoder.weight.dims();
        let [_, actions] = self.policy_mean.weight.dims();
        MlpSizes {
            sensor,
            motion,
            hidden,
            actions,
        }
    }

    /// sensor [N, B], motion [N, M] (normalised) -> mean [N, A], value [N].
    pub fn forward(&self, sensor: Tensor<2>, motion: Tensor<2>) -> Heads {
        let s = self.sensor_encoder.forward(sensor).tanh();
        let m = self.motion_encoder.forward(motion).tanh();
        let shared = Tensor::cat(vec![s, m], 1);
        let p = self.policy_hidden.forward(shared.clone()).tanh();
        let v = self.value_hidden.forward(shared).tanh();
        Heads {
            mean: self.policy_mean.forward(p),
            value: self.value_out.forward(v).squeeze_dim(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthogonal_is_orthonormal_times_gain() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        for (rows, cols) in [(6, 4), (4, 6), (5, 5)] {
            let m = orthogonal(rows, cols, 2.0, &mut rng);
            // The Gram matrix of the shorter side is 4 I.
            let short = rows.min(cols);
            for a in 0..short {
                for b in 0..short {
                    let dot: f64 = if rows >= cols {
                        (0..rows).map(|r| m[r * cols + a] * m[r * cols + b]).sum()
                    } else {
                        (0..cols).map(|c| m[a * cols + c] * m[b * cols + c]).sum()
                    };
                    let want = if a == b { 4.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-9, "{rows}x{cols} {a},{b}: {dot}");
                }
            }
        }
    }

    #[test]
    fn same_seed_same_network() {
        let device = Device::flex();
        let sizes = MlpSizes {
            sensor: 5,
            motion: 8,
            hidden: 16,
            actions: 2,
        };
        let a = ObstacleNet::new(sizes, -0.5, 9, &device);
        let b = ObstacleNet::new(sizes, -0.5, 9, &device);
        let x = Tensor::<2>::ones([3, 5], &device);
        let m = Tensor::<2>::ones([3, 8], &device);
        let (ha, hb) = (a.forward(x.clone(), m.clone()), b.forward(x, m));
        assert_eq!(
            ha.value.into_data().try_to_vec::<f32>().unwrap(),
            hb.value.into_data().try_to_vec::<f32>().unwrap()
        );
        assert_eq!(a.sizes(), sizes);
    }
}
