//! The obstacle network's forward pass on plain f32 rows, for sampling rollouts.
//!
//! Rollouts evaluate the network once per environment and step, 16 rows at a time:
//! through burn's tensors that costs about 4 us a row, most of it in libm's scalar
//! `tanhf` and in building tensors for a few hundred multiply-adds. The weights are
//! copied out of the burn network once per iteration (they do not change during a
//! rollout) and the same layers run here, vectorised across each layer's outputs.
//! The update still runs on burn, whose autodiff this does not replace. The two
//! forward passes agree bit for bit (tested): each output sums its inputs in order with
//! fused multiply-adds from zero and adds the bias after, as burn's matrix kernel does,
//! and tanh is libm's, ported; so a seed trains the same network as before.

use crate::net::{MlpSizes, ObstacleNet};
use crate::rollout::Policy;
use auv_msgs::dispatched;
use burn::nn::Linear;
use burn::prelude::*;
use rayon::prelude::*;

/// tanh, bit for bit as glibc's `tanhf` (fdlibm's algorithm through `expm1f`), which
/// burn's forward pass calls: ported so it inlines into the row loop instead of two
/// library calls per value, and so a seed's training run (and the shipped models it
/// rebuilds) is unchanged by sampling rollouts here. Checked against `f32::tanh` on
/// every 97th float in the tests, and on all 2^32 of them once (both agreed).
#[inline(always)]
fn tanh(x: f32) -> f32 {
    let jx = x.to_bits();
    let ix = jx & 0x7fff_ffff;
    let positive = jx >> 31 == 0;
    if ix >= 0x7f80_0000 {
        // tanh(+-inf) = +-1, tanh(NaN) = NaN.
        return if positive {
            1.0 / x + 1.0
        } else {
            1.0 / x - 1.0
        };
    }
    let z = if ix < 0x41b0_0000 {
        // |x| < 22
        if ix == 0 {
            return x;
        }
        if ix < 0x2400_0000 {
            // |x| < 2^-55
            return x * (1.0 + x);
        }
        if ix >= 0x3f80_0000 {
            // |x| >= 1
            let t = expm1(2.0 * x.abs());
            1.0 - 2.0 / (t + 2.0)
        } else {
            let t = expm1(-2.0 * x.abs());
            -t / (t + 2.0)
        }
    } else {
        1.0 - 1.0e-30
    };
    if positive { z } else { -z }
}

/// fdlibm's `expm1f` constants by their bits, as glibc writes them: ln 2 in two parts,
/// 1 / ln 2, and the polynomial's coefficients.
const LN2_HI: f32 = f32::from_bits(0x3f31_7180);
const LN2_LO: f32 = f32::from_bits(0x3717_f7d1);
const INVLN2: f32 = f32::from_bits(0x3fb8_aa3b);
const Q1: f32 = f32::from_bits(0xbd08_8889);
const Q2: f32 = f32::from_bits(0x3ad0_0d01);
const Q3: f32 = f32::from_bits(0xb8a6_70cd);
const Q4: f32 = f32::from_bits(0x3686_7e54);
const Q5: f32 = f32::from_bits(0xb457_edbb);

/// expm1f's rational approximation on the reduced argument `r`: (r^2 / 2, the
/// correction term e before the reduction's error is folded in).
#[inline(always)]
fn expm1_poly(r: f32) -> (f32, f32) {
    let hfx = 0.5 * r;
    let hxs = r * hfx;
    let r1 = 1.0 + hxs * (Q1 + hxs * (Q2 + hxs * (Q3 + hxs * (Q4 + hxs * Q5))));
    let t = 3.0 - r1 * hfx;
    (hxs, hxs * ((r1 - t) / (6.0 - r * t)))
}

/// glibc's `expm1f` (fdlibm), for [`tanh`]'s arguments and any other.
#[inline(always)]
fn expm1(x: f32) -> f32 {
    const HUGE: f32 = 1.0e+30;
    const TINY: f32 = 1.0e-30;
    const O_THRESHOLD: f32 = f32::from_bits(0x42b1_7180);
    let bits = x.to_bits();
    let negative = bits >> 31 != 0;
    let hx = bits & 0x7fff_ffff;
    if hx >= 0x4195_b844 {
        // |x| >= 27 ln2
        if hx >= 0x42b1_7218 {
            // |x| >= 88.72...
            if hx > 0x7f80_0000 {
                return x + x;
            }
            if hx == 0x7f80_0000 {
                return if negative { -1.0 } else { x };
            }
            if x > O_THRESHOLD {
                return HUGE * HUGE;
            }
        }
        if negative {
            return TINY - 1.0;
        }
    }
    let (x, c, k) = if hx > 0x3eb1_7218 {
        // |x| > 0.5 ln2
        let (hi, lo, k) = if hx < 0x3f85_1592 {
            // and |x| < 1.5 ln2
            if negative {
                (x + LN2_HI, -LN2_LO, -1)
            } else {
                (x - LN2_HI, LN2_LO, 1)
            }
        } else {
            let k = (INVLN2 * x + if negative { -0.5 } else { 0.5 }) as i32;
            let t = k as f32;
            (x - t * LN2_HI, t * LN2_LO, k)
        };
        let reduced = hi - lo;
        (reduced, (hi - reduced) - lo, k)
    } else if hx < 0x3300_0000 {
        // |x| < 2^-25
        let t = HUGE + x;
        return x - (t - (HUGE + x));
    } else {
        (x, 0.0, 0)
    };
    let (hxs, mut e) = expm1_poly(x);
    if k == 0 {
        return x - (x * e - hxs);
    }
    e = x * (e - c) - c;
    e -= hxs;
    if k == -1 {
        return 0.5 * (x - e) - 0.5;
    }
    if k == 1 {
        return if x < -0.25 {
            -2.0 * (e - (x + 0.5))
        } else {
            1.0 + 2.0 * (x - e)
        };
    }
    let exponent = |y: f32| f32::from_bits(y.to_bits().wrapping_add((k << 23) as u32));
    if k <= -2 || k > 56 {
        let y = 1.0 - (e - x);
        let y = if k == 128 {
            y * 2.0 * f32::from_bits(0x7f00_0000)
        } else {
            exponent(y)
        };
        return y - 1.0;
    }
    if k < 23 {
        let t = f32::from_bits(0x3f80_0000 - (0x0100_0000 >> k));
        exponent(t - (e - x))
    } else {
        let t = f32::from_bits(((0x7f - k) << 23) as u32);
        exponent(x - (e + t) + 1.0)
    }
}

dispatched! {
    /// The AVX2 copy of [`tanh_slice_kernel`] where the CPU has it, as
    /// [`affine_kernel`] runs it: what the tests check against libm.
    #[cfg(test)]
    fn tanh_slice(v: &mut [f32]) => tanh_slice_kernel
}

/// [`tanh`] of every value, eight at a time by [`tanh_lanes`].
#[inline(always)]
fn tanh_slice_kernel(v: &mut [f32]) {
    let mut lanes = v.chunks_exact_mut(LANES);
    for chunk in &mut lanes {
        tanh_lanes(chunk.try_into().expect("eight lanes"));
    }
    for x in lanes.into_remainder() {
        *x = tanh(*x);
    }
}

/// [`tanh`] of eight lanes, bit for bit. Where 2^-24 <= |x| < 22 (all but zeros, tiny
/// values, the saturated and NaN), every lane computes every branch [`tanh`] and
/// [`expm1`] could take there and keeps the one they take, so the loop has no branch
/// and vectorises (the scalar port's branches and divisions were most of a rollout's
/// policy forward pass). A chunk with any other lane is redone by [`tanh`].
#[inline(always)]
fn tanh_lanes(v: &mut [f32; LANES]) {
    let mut out = [0.0f32; LANES];
    let mut rare = false;
    for (o, &x) in out.iter_mut().zip(v.iter()) {
        let ix = x.to_bits() & 0x7fff_ffff;
        rare |= !(0x3380_0000..0x41b0_0000).contains(&ix);
        // tanh: expm1(2|x|) for |x| >= 1, expm1(-2|x|) below.
        let a = f32::from_bits(ix);
        let big = ix >= 0x3f80_0000;
        let y = if big { 2.0 * a } else { -2.0 * a };
        // expm1(y), 2^-23 <= |y| < 44: the argument reduced by k ln2.
        let hy = y.to_bits() & 0x7fff_ffff;
        let negative = y < 0.0;
        let rounded = (INVLN2 * y + if negative { -0.5 } else { 0.5 }) as i32;
        let k = match (hy > 0x3eb1_7218, hy < 0x3f85_1592) {
            (false, _) => 0,
            (true, true) => {
                if negative {
                    -1
                } else {
                    1
                }
            }
            (true, false) => rounded,
        };
        let tk = k as f32;
        let hi = y - tk * LN2_HI;
        let lo = tk * LN2_LO;
        let r = hi - lo;
        let c = (hi - r) - lo;
        let (hxs, e0) = expm1_poly(r);
        let e = (r * (e0 - c) - c) - hxs;
        let scaled = |y: f32| f32::from_bits(y.to_bits().wrapping_add((k << 23) as u32));
        let mid = f32::from_bits(0x3f80_0000 - 0x0100_0000u32.wrapping_shr(k as u32));
        let high = f32::from_bits(((0x7f - k) << 23) as u32);
        let m = if k == 0 {
            r - (r * e0 - hxs)
        } else if k == -1 {
            0.5 * (r - e) - 0.5
        } else if k == 1 {
            if r < -0.25 {
                -2.0 * (e - (r + 0.5))
            } else {
                1.0 + 2.0 * (r - e)
            }
        } else if k <= -2 || k > 56 {
            scaled(1.0 - (e - r)) - 1.0
        } else if k < 23 {
            scaled(mid - (e - r))
        } else {
            scaled(r - (e + high) + 1.0)
        };
        let q = if big { 2.0 } else { -m } / (m + 2.0);
        let z = if big { 1.0 - q } else { q };
        *o = if x.to_bits() >> 31 == 0 { z } else { -z };
    }
    if rare {
        for (o, &x) in out.iter_mut().zip(v.iter()) {
            *o = tanh(x);
        }
    }
    *v = out;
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

    /// One row of a batch of `batch` rows: `out` (output floats) = x W + b, then tanh
    /// where `squash`.
    fn row(&self, x: &[f32], out: &mut [f32], squash: bool, batch: usize) {
        if let [out] = out {
            // One output: burn's matrix kernel sums it as a dot product, by the
            // method it picks for the batch's size.
            *out = if batch <= HORIZONTAL_ROWS {
                dot_horizontal(x, &self.weight)
            } else {
                dot_rows(x, &self.weight)
            } + self.bias[0];
            if squash {
                *out = tanh(*out);
            }
            return;
        }
        affine(&self.weight, &self.bias, x, out, squash);
    }
}

dispatched! {
    fn affine(weight: &[f32], bias: &[f32], x: &[f32], out: &mut [f32], squash: bool) => affine_kernel
}

dispatched! {
    fn dot_horizontal(x: &[f32], w: &[f32]) -> f32 => dot_horizontal_kernel
}

dispatched! {
    fn dot_rows(x: &[f32], w: &[f32]) -> f32 => dot_rows_kernel
}

/// Up to this many rows, a one-output layer goes through gemm's "horizontal" kernel
/// (`m * n <= 16 * 16`), beyond through its row-major matrix-vector product.
const HORIZONTAL_ROWS: usize = 256;

/// Lanes of gemm's AVX2 kernels.
const LANES: usize = 8;

/// gemm's AVX2 sum of 8 lanes: the halves added, then (0 + 2) + (1 + 3).
#[inline(always)]
fn reduce_lanes(a: [f32; LANES]) -> f32 {
    let b = [a[0] + a[4], a[1] + a[5], a[2] + a[6], a[3] + a[7]];
    (b[0] + b[2]) + (b[1] + b[3])
}

/// x . w as gemm's horizontal kernel: 8 lane sums by fused multiply-add, the tail
/// zero-padded, then [`reduce_lanes`].
#[inline(always)]
fn dot_horizontal_kernel(x: &[f32], w: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    for (x, w) in x.chunks(LANES).zip(w.chunks(LANES)) {
        for ((a, &x), &w) in acc.iter_mut().zip(x).zip(w) {
            *a = x.mul_add(w, *a);
        }
    }
    reduce_lanes(acc)
}

/// x . w as gemm's row-major matrix-vector product: 8 accumulators of 8 lanes over
/// blocks of 64, summed pairwise, then blocks of 8 into the first, [`reduce_lanes`],
/// and the tail one at a time.
#[inline(always)]
fn dot_rows_kernel(x: &[f32], w: &[f32]) -> f32 {
    let k = x.len();
    let mut acc = [[0.0f32; LANES]; 8];
    let mut depth = 0;
    while depth + 8 * LANES <= k {
        for (j, acc) in acc.iter_mut().enumerate() {
            let at = depth + j * LANES;
            for (l, a) in acc.iter_mut().enumerate() {
                *a = x[at + l].mul_add(w[at + l], *a);
            }
        }
        depth += 8 * LANES;
    }
    let add = |a: [f32; LANES], b: [f32; LANES]| std::array::from_fn(|l| a[l] + b[l]);
    let (a0, a2, a4, a6) = (
        add(acc[0], acc[1]),
        add(acc[2], acc[3]),
        add(acc[4], acc[5]),
        add(acc[6], acc[7]),
    );
    let mut a0: [f32; LANES] = add(add(a0, a2), add(a4, a6));
    while depth + LANES <= k {
        for (l, a) in a0.iter_mut().enumerate() {
            *a = x[depth + l].mul_add(w[depth + l], *a);
        }
        depth += LANES;
    }
    let mut sum = a0[0];
    for &a in &a0[1..] {
        sum += a;
    }
    for (&x, &w) in x[depth..].iter().zip(&w[depth..]) {
        sum = x.mul_add(w, sum);
    }
    sum
}

/// Each output sums its inputs in order by fused multiply-adds from zero (the order of
/// gemm's AVX2 microkernel, and of its column-major product for one row), then adds
/// the bias, as burn's linear layer does. The outputs go in blocks held in registers
/// across the inputs (summing into `out` itself stores every partial sum): [`WIDE`]
/// at a time, then [`LANES`], then one at a time. A block of 64 is eight independent
/// chains of fused multiply-adds, enough to hide their latency on two FMA ports (a
/// block of 16 was two, and the kernel waited on them). `mul_add` is one instruction
/// in the AVX2+FMA copy and a libm call (slow but exact) in the baseline one.
#[inline(always)]
fn affine_kernel(weight: &[f32], bias: &[f32], x: &[f32], out: &mut [f32], squash: bool) {
    let n = out.len();
    let wide = n / WIDE * WIDE;
    for start in (0..wide).step_by(WIDE) {
        affine_block::<WIDE>(weight, bias, x, out, start);
    }
    let lanes = wide + (n - wide) / LANES * LANES;
    for start in (wide..lanes).step_by(LANES) {
        affine_block::<LANES>(weight, bias, x, out, start);
    }
    for (o, (out, &b)) in out.iter_mut().zip(bias).enumerate().skip(lanes) {
        let acc = x
            .iter()
            .zip(weight.chunks_exact(n))
            .fold(0.0f32, |acc, (&xi, w)| xi.mul_add(w[o], acc));
        *out = acc + b;
    }
    if squash {
        tanh_slice_kernel(out);
    }
}

/// Outputs `start..start + B` of [`affine_kernel`].
#[inline(always)]
fn affine_block<const B: usize>(
    weight: &[f32],
    bias: &[f32],
    x: &[f32],
    out: &mut [f32],
    start: usize,
) {
    let n = out.len();
    let mut acc = [0.0f32; B];
    for (&xi, w) in x.iter().zip(weight.chunks_exact(n)) {
        let w: &[f32; B] = w[start..start + B].try_into().expect("a block");
        for (a, &w) in acc.iter_mut().zip(w) {
            *a = xi.mul_add(w, *a);
        }
    }
    for ((o, a), &b) in out[start..start + B]
        .iter_mut()
        .zip(acc)
        .zip(&bias[start..])
    {
        *o = a + b;
    }
}

/// Outputs summed together in the widest block: eight AVX registers.
const WIDE: usize = 64;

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

    /// One normalised observation of a batch of `batch` -> (mean into `mean`, value);
    /// `scratch` holds the hidden activations (any length, resized here) so rows
    /// allocate nothing.
    fn forward_row(
        &self,
        sensor: &[f32],
        motion: &[f32],
        mean: &mut [f32],
        scratch: &mut Vec<f32>,
        batch: usize,
    ) -> f32 {
        let h = self.sizes.hidden;
        scratch.resize(3 * h, 0.0);
        let (shared, hidden) = scratch.split_at_mut(2 * h);
        let (s, m) = shared.split_at_mut(h);
        self.sensor_encoder.row(sensor, s, true, batch);
        self.motion_encoder.row(motion, m, true, batch);
        self.policy_hidden.row(shared, hidden, true, batch);
        self.policy_mean.row(hidden, mean, false, batch);
        self.value_hidden.row(shared, hidden, true, batch);
        let mut value = [0.0f32];
        self.value_out.row(hidden, &mut value, false, batch);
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
                        n,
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
    fn tanh_is_libms_bit_for_bit() {
        let ends = [
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN,
            1e-40,
            -0.0,
            22.0,
        ];
        let differ = (0..=u32::MAX / 97)
            .map(|i| f32::from_bits(i * 97))
            .chain(ends)
            .filter(|x| tanh(*x).to_bits() != x.tanh().to_bits() && !x.is_nan())
            .take(3)
            .collect::<Vec<_>>();
        assert!(differ.is_empty(), "tanh differs from libm's at {differ:?}");
        assert!(tanh(f32::NAN).is_nan());
    }

    #[test]
    fn tanh_by_eights_is_libms_bit_for_bit() {
        // Every 97th float, then runs of one value (chunks with no rare lane) around
        // each branch of expm1 (k = 0, -1, 1, 2..22, 23..56, 57..) and tanh (|x| = 1).
        let mut values: Vec<f32> = (0..=u32::MAX / 97)
            .map(|i| f32::from_bits(i * 97))
            .collect();
        for edge in [0.17f32, 0.26, 0.52, 0.99, 1.0, 1.01, 3.0, 8.0, 19.0, 21.99] {
            for x in [edge, -edge, f32::from_bits(edge.to_bits() + 1)] {
                values.extend([x; LANES]);
            }
        }
        let mut got = values.clone();
        tanh_slice(&mut got);
        let differ = values
            .iter()
            .zip(&got)
            .filter(|(x, y)| y.to_bits() != x.tanh().to_bits() && !x.is_nan())
            .take(3)
            .collect::<Vec<_>>();
        assert!(
            differ.is_empty(),
            "(x, tanh) differ from libm's at {differ:?}"
        );
    }

    #[test]
    fn rows_are_burns_forward_pass_bit_for_bit() {
        let device = Device::flex();
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        for (hidden, rows_n, seed) in [
            (64, 1, 4),
            (64, 16, 5),
            (64, 37, 6),
            (128, 32, 7),
            (64, 300, 8),
        ] {
            let sizes = MlpSizes {
                sensor: 5,
                motion: 8,
                hidden,
                actions: 2,
            };
            let net = ObstacleNet::new(sizes, -0.5, seed, &device);
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n)
                    .map(|_| {
                        let z: f32 = StandardNormal.sample(&mut rng);
                        2.0 * z
                    })
                    .collect()
            };
            let (sensor, motion) = (draw(rows_n * 5), draw(rows_n * 8));
            let plain = PlainNet::of(&net);
            let heads = net.forward(rows(&sensor, 5, &device), rows(&motion, 8, &device));
            let (mean, value) = plain.evaluate(&sensor, &motion);
            assert_eq!(
                mean,
                floats(heads.mean.flatten::<1>(0, 1)),
                "hidden {hidden}, {rows_n} rows"
            );
            assert_eq!(value, floats(heads.value), "hidden {hidden}, {rows_n} rows");
            assert_eq!(Policy::log_std(&plain), vec![-0.5; 2]);
        }
    }
}
