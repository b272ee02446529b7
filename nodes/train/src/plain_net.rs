//! The obstacle network's forward pass on plain f32 rows, for sampling rollouts.
//!
//! Rollouts evaluate the network once per environment and step, 16 rows at a time:
//! through burn's tensors that costs about 4 us a row, most of it in libm's scalar
//! `tanhf` and in building tensors for a few hundred multiply-adds. The weights are
//! copied out of the burn network once per iteration (they do not change during a
//! rollout) and the same layers run here, with a branch-free tanh that vectorises.
//! The update still runs on burn, whose autodiff this does not replace; the two
//! forward passes agree to float rounding (tested), so the importance ratios of the
//! first epoch start at 1.

use crate::net::{MlpSizes, ObstacleNet};
use crate::rollout::Policy;
use auv_msgs::dispatched;
use burn::nn::Linear;
use burn::prelude::*;
use rayon::prelude::*;

/// tanh within 6e-7 (relative) of the exact value over all of f32, without
/// branches so loops over it vectorise: the [13/6] rational approximation Eigen
/// uses (`generic_fast_tanh_float`), on x clamped to where tanh rounds to +-1.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    const A1: f32 = 4.893_524_6e-3;
    const A3: f32 = 6.372_619_3e-4;
    const A5: f32 = 1.485_722_4e-5;
    const A7: f32 = 5.122_297e-8;
    const A9: f32 = -8.604_672e-11;
    const A11: f32 = 2.000_188e-13;
    const A13: f32 = -2.760_768_5e-16;
    const B0: f32 = 4.893_525e-3;
    const B2: f32 = 2.268_434_6e-3;
    const B4: f32 = 1.185_347_1e-4;
    const B6: f32 = 1.198_258_4e-6;
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let p = x2 * A13 + A11;
    let p = x2 * p + A9;
    let p = x2 * p + A7;
    let p = x2 * p + A5;
    let p = x2 * p + A3;
    let p = x2 * p + A1;
    let q = x2 * B6 + B4;
    let q = x2 * q + B2;
    let q = x2 * q + B0;
    x * p / q
}

/// y = x W + b for rows of `input` floats, W [input, output] row-major as burn keeps it.
#[derive(Debug, Clone)]
struct Layer {
    weight: Vec<f32>,
    bias: Vec<f32>,
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .try_to_vec::<f32>()
        .expect("the network's parameters are f32")
}

impl Layer {
    fn of(linear: &Linear) -> Layer {
        let [_, output] = linear.weight.dims();
        Layer {
            weight: floats(linear.weight.val()),
            bias: linear
                .bias
                .as_ref()
                .map_or_else(|| vec![0.0; output], |b| floats(b.val())),
        }
    }

    /// One row: `out` (output floats) = x W + b, then tanh where `squash`.
    fn row(&self, x: &[f32], out: &mut [f32], squash: bool) {
        affine(&self.weight, &self.bias, x, out, squash);
    }
}

dispatched! {
    fn affine(weight: &[f32], bias: &[f32], x: &[f32], out: &mut [f32], squash: bool) => affine_kernel
}

/// Outputs are summed in blocks of [`BLOCK`] held in registers across the inputs
/// (summing into `out` itself stores every partial sum), then one at a time. The
/// multiplies and adds stay apart, not `mul_add`: on the baseline target that is a
/// libm call, many times slower than the two instructions.
#[inline(always)]
fn affine_kernel(weight: &[f32], bias: &[f32], x: &[f32], out: &mut [f32], squash: bool) {
    let n = out.len();
    let blocks = n / BLOCK * BLOCK;
    for start in (0..blocks).step_by(BLOCK) {
        let mut acc: [f32; BLOCK] = bias[start..start + BLOCK].try_into().expect("a block");
        for (&xi, w) in x.iter().zip(weight.chunks_exact(n)) {
            let w: &[f32; BLOCK] = w[start..start + BLOCK].try_into().expect("a block");
            for (a, &w) in acc.iter_mut().zip(w) {
                *a += xi * w;
            }
        }
        out[start..start + BLOCK].copy_from_slice(&acc);
    }
    for (o, (out, &b)) in out.iter_mut().zip(bias).enumerate().skip(blocks) {
        *out = x
            .iter()
            .zip(weight.chunks_exact(n))
            .fold(b, |acc, (&xi, w)| acc + xi * w[o]);
    }
    if squash {
        out.iter_mut().for_each(|o| *o = tanh(*o));
    }
}

/// Outputs summed together: two AVX registers.
const BLOCK: usize = 16;

/// A copy of an [`ObstacleNet`]'s weights that evaluates rows without burn.
#[derive(Debug, Clone)]
pub struct PlainNet {
    sizes: MlpSizes,
    sensor_encoder: Layer,
    motion_encoder: Layer,
    policy_hidden: Layer,
    policy_mean: Layer,
    value_hidden: Layer,
    value_out: Layer,
    log_std: Vec<f32>,
}

impl PlainNet {
    pub fn of(net: &ObstacleNet) -> PlainNet {
        PlainNet {
            sizes: net.sizes(),
            sensor_encoder: Layer::of(&net.sensor_encoder),
            motion_encoder: Layer::of(&net.motion_encoder),
            policy_hidden: Layer::of(&net.policy_hidden),
            policy_mean: Layer::of(&net.policy_mean),
            value_hidden: Layer::of(&net.value_hidden),
            value_out: Layer::of(&net.value_out),
            log_std: floats(net.log_std.val()),
        }
    }

    pub fn sizes(&self) -> MlpSizes {
        self.sizes
    }

    /// One normalised observation -> (mean into `mean`, value); `scratch` holds the
    /// hidden activations (any length, resized here) so rows allocate nothing.
    pub fn forward_row(
        &self,
        sensor: &[f32],
        motion: &[f32],
        mean: &mut [f32],
        scratch: &mut Vec<f32>,
    ) -> f32 {
        let h = self.sizes.hidden;
        scratch.resize(3 * h, 0.0);
        let (shared, hidden) = scratch.split_at_mut(2 * h);
        let (s, m) = shared.split_at_mut(h);
        self.sensor_encoder.row(sensor, s, true);
        self.motion_encoder.row(motion, m, true);
        self.policy_hidden.row(shared, hidden, true);
        self.policy_mean.row(hidden, mean, false);
        self.value_hidden.row(shared, hidden, true);
        let mut value = [0.0f32];
        self.value_out.row(hidden, &mut value, false);
        value[0]
    }
}

impl Policy for PlainNet {
    /// Rows in one chunk per thread: a rollout's rows are few (one per environment)
    /// and each is some microseconds, so more chunks would only add fork-join.
    fn evaluate(&self, sensor: &[f32], motion: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let MlpSizes {
            sensor: b,
            motion: m,
            actions: a,
            ..
        } = self.sizes;
        let n = sensor.len() / b;
        let per = n.div_ceil(rayon::current_num_threads()).max(1);
        let mut mean = vec![0.0; n * a];
        let mut value = vec![0.0; n];
        mean.par_chunks_mut(per * a)
            .zip(value.par_chunks_mut(per))
            .zip(sensor.par_chunks(per * b).zip(motion.par_chunks(per * m)))
            .for_each(|((mean, value), (sensor, motion))| {
                let mut scratch = Vec::new();
                for (i, v) in value.iter_mut().enumerate() {
                    *v = self.forward_row(
                        &sensor[i * b..(i + 1) * b],
                        &motion[i * m..(i + 1) * m],
                        &mut mean[i * a..(i + 1) * a],
                        &mut scratch,
                    );
                }
            });
        (mean, value)
    }

    fn log_std(&self) -> Vec<f32> {
        self.log_std.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::rows;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn tanh_is_within_float_rounding_everywhere() {
        let mut worst = 0.0f64;
        let mut x = -20.0f32;
        while x <= 20.0 {
            let exact = f64::from(x).tanh();
            let err = (f64::from(tanh(x)) - exact).abs() / exact.abs().max(1e-30);
            worst = worst.max(err);
            x += 1.0e-4;
        }
        assert!(worst < 6e-7, "worst relative error {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert!((1.0 - tanh(f32::INFINITY)) < 3e-7, "saturates at 1");
        assert!((1.0 + tanh(f32::NEG_INFINITY)) < 3e-7, "saturates at -1");
        assert!(tanh(f32::NAN).is_nan(), "NaN stays NaN");
    }

    #[test]
    fn rows_match_burns_forward_pass() {
        let device = Device::flex();
        let sizes = MlpSizes {
            sensor: 5,
            motion: 8,
            hidden: 64,
            actions: 2,
        };
        let net = ObstacleNet::new(sizes, -0.5, 4, &device);
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let mut draw = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| {
                    let z: f32 = StandardNormal.sample(&mut rng);
                    2.0 * z
                })
                .collect()
        };
        let (sensor, motion) = (draw(37 * 5), draw(37 * 8));
        let plain = PlainNet::of(&net);
        let heads = net.forward(rows(&sensor, 5, &device), rows(&motion, 8, &device));
        let (want_mean, want_value) = (floats(heads.mean.flatten::<1>(0, 1)), floats(heads.value));
        let (mean, value) = plain.evaluate(&sensor, &motion);
        let worst = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max)
        };
        assert!(
            worst(&mean, &want_mean) < 1e-5,
            "means differ by {}",
            worst(&mean, &want_mean)
        );
        assert!(
            worst(&value, &want_value) < 1e-5,
            "values differ by {}",
            worst(&value, &want_value)
        );
        assert_eq!(Policy::log_std(&plain), vec![-0.5; 2]);
    }
}
