//! The CPU backend's 2D convolution (vendor/burn-flex's im2col + gemm kernels) against a
//! direct double-precision convolution written out here: the forward pass and both
//! gradients, for the DQN encoder's three layers and for the options those layers do
//! not use (asymmetric padding, dilation, groups); and the same bits on one thread as
//! on two.

use burn::prelude::*;
use burn::tensor::module::conv2d;
use burn::tensor::ops::ConvOptions;
use rand::SeedableRng;
use rand_distr::{Distribution, Uniform};
use rand_pcg::Pcg64Mcg;

/// One convolution: input [n, c, h, w], weight [oc, c / groups, kh, kw].
#[derive(Clone)]
struct Case {
    input: [usize; 4],
    weight: [usize; 4],
    options: ConvOptions<2>,
}

impl Case {
    fn new(input: [usize; 4], weight: [usize; 4], stride: usize) -> Case {
        Case {
            input,
            weight,
            options: ConvOptions::new([stride, stride], [0, 0], [1, 1], 1),
        }
    }

    fn out(&self) -> [usize; 2] {
        [0, 1].map(|i| {
            let (b, e) = self.options.padding[i];
            let span = self.options.dilation[i] * (self.weight[2 + i] - 1) + 1;
            (self.input[2 + i] + b + e - span) / self.options.stride[i] + 1
        })
    }
}

fn random(n: usize, rng: &mut Pcg64Mcg) -> Vec<f32> {
    let u = Uniform::new(-1.0f32, 1.0).unwrap();
    (0..n).map(|_| u.sample(rng)).collect()
}

/// The direct convolution in f64: y, and for the loss sum(y * g) the gradients of the
/// weight and the input.
fn reference(case: &Case, x: &[f32], w: &[f32], g: &[f32]) -> [Vec<f64>; 3] {
    let [n, c, h, wd] = case.input;
    let [oc, cg, kh, kw] = case.weight;
    let [oh, ow] = case.out();
    let o = &case.options;
    let ocg = oc / o.groups;
    let mut y = vec![0.0; n * oc * oh * ow];
    let mut dw = vec![0.0; w.len()];
    let mut dx = vec![0.0; x.len()];
    for b in 0..n {
        for m in 0..oc {
            let group = m / ocg;
            for oy in 0..oh {
                for ox in 0..ow {
                    let yi = ((b * oc + m) * oh + oy) * ow + ox;
                    for ci in 0..cg {
                        let ch = group * cg + ci;
                        for ky in 0..kh {
                            for kx in 0..kw {
                                let iy = (oy * o.stride[0] + ky * o.dilation[0]) as isize
                                    - o.padding[0].0 as isize;
                                let ix = (ox * o.stride[1] + kx * o.dilation[1]) as isize
                                    - o.padding[1].0 as isize;
                                if iy < 0 || ix < 0 || iy >= h as isize || ix >= wd as isize {
                                    continue;
                                }
                                let xi = ((b * c + ch) * h + iy as usize) * wd + ix as usize;
                                let wi = ((m * cg + ci) * kh + ky) * kw + kx;
                                y[yi] += x[xi] as f64 * w[wi] as f64;
                                dw[wi] += g[yi] as f64 * x[xi] as f64;
                                dx[xi] += g[yi] as f64 * w[wi] as f64;
                            }
                        }
                    }
                }
            }
        }
    }
    [y, dw, dx]
}

/// burn's y, weight gradient and input gradient for the loss sum(y * g).
fn burn(case: &Case, x: &[f32], w: &[f32], g: &[f32]) -> [Vec<f32>; 3] {
    let d = Device::flex().autodiff();
    let [oh, ow] = case.out();
    let xt = Tensor::<4>::from_data(TensorData::new(x.to_vec(), case.input), &d).require_grad();
    let wt = Tensor::<4>::from_data(TensorData::new(w.to_vec(), case.weight), &d).require_grad();
    let gt = Tensor::<4>::from_data(
        TensorData::new(g.to_vec(), [case.input[0], case.weight[0], oh, ow]),
        &d,
    );
    let y = conv2d(xt.clone(), wt.clone(), None, case.options.clone());
    let grads = (y.clone() * gt).sum().backward();
    let vec = |t: Tensor<4>| t.into_data().try_to_vec::<f32>().unwrap();
    [
        vec(y.inner()),
        vec(wt.grad(&grads).unwrap()),
        vec(xt.grad(&grads).unwrap()),
    ]
}

fn inputs(case: &Case, seed: u64) -> [Vec<f32>; 3] {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let [oh, ow] = case.out();
    [
        random(case.input.iter().product(), &mut rng),
        random(case.weight.iter().product(), &mut rng),
        random(case.input[0] * case.weight[0] * oh * ow, &mut rng),
    ]
}

fn assert_matches_reference(name: &str, case: &Case) {
    let [x, w, g] = inputs(case, 7);
    let ours = burn(case, &x, &w, &g);
    let exact = reference(case, &x, &w, &g);
    for (what, (a, b)) in ["output", "weight gradient", "input gradient"]
        .iter()
        .zip(ours.iter().zip(&exact))
    {
        assert_eq!(a.len(), b.len(), "{name}: {what} size");
        let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (i, (&a, &b)) in a.iter().zip(b).enumerate() {
            assert!(
                (a as f64 - b).abs() <= 2e-5 * scale,
                "{name}: {what}[{i}] is {a}, the direct convolution gives {b}"
            );
        }
    }
}

#[test]
fn the_dqn_encoder_layers_match_a_direct_convolution() {
    assert_matches_reference("conv1", &Case::new([3, 1, 84, 84], [32, 1, 8, 8], 4));
    assert_matches_reference("conv2", &Case::new([3, 32, 20, 20], [64, 32, 4, 4], 2));
    assert_matches_reference("conv3", &Case::new([3, 64, 9, 9], [64, 64, 3, 3], 1));
}

#[test]
fn padding_dilation_and_groups_match_a_direct_convolution() {
    let mut padded = Case::new([2, 3, 11, 9], [4, 3, 3, 4], 2);
    padded.options.padding = [(1, 2), (3, 0)];
    assert_matches_reference("asymmetric padding", &padded);
    let mut wide = Case::new([2, 2, 1, 1], [3, 2, 3, 3], 1);
    wide.options.padding = [(4, 0), (4, 0)];
    assert_matches_reference("padding wider than the input", &wide);
    let mut dilated = Case::new([2, 2, 13, 12], [3, 2, 3, 3], 1);
    dilated.options.dilation = [2, 3];
    dilated.options.padding = [(2, 2), (1, 1)];
    assert_matches_reference("dilation", &dilated);
    let mut grouped = Case::new([2, 6, 10, 10], [4, 3, 3, 3], 1);
    grouped.options.groups = 2;
    assert_matches_reference("groups", &grouped);
    assert_matches_reference("1x1", &Case::new([2, 8, 5, 5], [4, 8, 1, 1], 1));
}

#[test]
fn the_convolution_gives_the_same_bits_on_one_thread_as_on_two() {
    let case = Case::new([64, 32, 20, 20], [64, 32, 4, 4], 2);
    let [x, w, g] = inputs(&case, 11);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| burn(&case, &x, &w, &g))
    };
    let (one, two) = (on(1), on(2));
    for (what, (a, b)) in ["output", "weight gradient", "input gradient"]
        .iter()
        .zip(one.iter().zip(&two))
    {
        assert!(
            a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits()),
            "the {what} differs between one thread and two"
        );
    }
}
