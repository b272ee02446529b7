//! The sensor's output: linear radiance to 8 bits through the colour cast and gamma
//! (one table lookup per sample), plus additive Gaussian noise in the 0-255 scale.

use super::{WyRand, fast_max, fast_min};

/// The encoding table is indexed by the top bits of the f32 radiance (exponent and 9
/// mantissa bits: a piecewise-linear logarithm, no sqrt or pow per pixel), covering
/// 16 octaves below 1; darker values encode as 0, brighter as full scale.
const ENCODE_MANTISSA_BITS: u32 = 9;
const ENCODE_OCTAVES: u32 = 16;
const ENCODE_SHIFT: u32 = 23 - ENCODE_MANTISSA_BITS;
const ENCODE_BASE: u32 = (127 - ENCODE_OCTAVES) << ENCODE_MANTISSA_BITS;
/// Entries below 1.0, plus one for 1.0 and above.
const ENCODE_ENTRIES: usize = (ENCODE_OCTAVES as usize) << ENCODE_MANTISSA_BITS;
/// Output values are kept in 1/16 DN so the noise adds in integers.
const SUBSTEPS: f64 = 16.0;
/// Length of the noise table: a shuffled set of exact Gaussian quantiles, read
/// from a random offset per row, so noise costs one vector add per sample.
const NOISE_ENTRIES: usize = 1 << 16;

/// Linear radiance to 8 bits: colour cast, gamma, noise, rounding.
pub(in crate::camera) struct Encoder {
    /// Per channel: output in 1/16 DN for the radiance bucket.
    tables: [Vec<i16>; 3],
    /// Gaussian noise in 1/16 DN, empty when the noise is off.
    noise: Vec<i16>,
    /// Row scratch: table indices, then encoded values in 1/16 DN.
    index: Vec<u32>,
    value: Vec<i16>,
}

/// The table index of a linear radiance: clamped in floats (so NaN and negatives
/// land on the first entry, 1 and above on the last), then the top bits.
#[inline(always)]
fn encode_index(v: f32) -> u32 {
    let lowest = f32::from_bits(ENCODE_BASE << ENCODE_SHIFT);
    // NaN falls to the lowest entry: fast_max returns its second operand.
    (fast_min(fast_max(v, lowest), 1.0).to_bits() >> ENCODE_SHIFT) - ENCODE_BASE
}

impl Encoder {
    pub fn new(cast_rgb: [f64; 3], gamma: f64, noise_std_dn: f64) -> Encoder {
        let per_octave = 1usize << ENCODE_MANTISSA_BITS;
        let tables = std::array::from_fn(|c| {
            (0..=ENCODE_ENTRIES)
                .map(|k| {
                    // The middle of the bucket (exactly 1 for the last entry; the first
                    // also holds everything darker, down to 0).
                    let linear = if k == ENCODE_ENTRIES {
                        1.0
                    } else if k == 0 {
                        0.0
                    } else {
                        let octave = (k / per_octave) as i32 - ENCODE_OCTAVES as i32;
                        let mantissa = (k % per_octave) as f64 + 0.5;
                        2f64.powi(octave) * (1.0 + mantissa / per_octave as f64)
                    };
                    let v = (linear * cast_rgb[c]).clamp(0.0, 1.0).powf(1.0 / gamma);
                    (255.0 * SUBSTEPS * v).round() as i16
                })
                .collect()
        });
        let mut noise: Vec<i16> = if noise_std_dn > 0.0 {
            (0..NOISE_ENTRIES)
                .map(|i| {
                    let p = (i as f64 + 0.5) / NOISE_ENTRIES as f64;
                    let n = (SUBSTEPS * noise_std_dn * normal_quantile(p)).round();
                    n.clamp(-8192.0, 8192.0) as i16
                })
                .collect()
        } else {
            Vec::new()
        };
        // Fisher-Yates with a fixed seed: the table is part of the sensor model.
        let mut rng = WyRand::new(0x0073_6875_6666_6c65);
        for i in (1..noise.len()).rev() {
            noise.swap(i, (rng.next() % (i as u64 + 1)) as usize);
        }
        Encoder {
            tables,
            noise,
            index: Vec::new(),
            value: Vec::new(),
        }
    }

    /// Encodes one row of rgb radiance into `out`, drawing noise from `rng`.
    pub fn encode_row(&mut self, row: &[f32], out: &mut [u8], rng: &mut WyRand) {
        let n = row.len().min(out.len()) / 3 * 3;
        self.index.resize(n, 0);
        for (i, &v) in self.index.iter_mut().zip(&row[..n]) {
            *i = encode_index(v);
        }
        self.value.resize(n, 0);
        let [tr, tg, tb] = &self.tables;
        let at = |t: &[i16], i: u32| t.get(i as usize).copied().unwrap_or(0);
        for (v, i) in self
            .value
            .chunks_exact_mut(3)
            .zip(self.index.chunks_exact(3))
        {
            v[0] = at(tr, i[0]);
            v[1] = at(tg, i[1]);
            v[2] = at(tb, i[2]);
        }
        // In i16 throughout (values <= 4080, noise within +/- 8192), which SSE2 adds,
        // shifts, clamps and packs to bytes directly.
        let half = (SUBSTEPS as i16) / 2;
        let to_u8 = |v: i16| ((v + half) >> 4).clamp(0, 255) as u8;
        let out = &mut out[..self.value.len()];
        let slack = self.noise.len().saturating_sub(self.value.len());
        if self.noise.is_empty() || slack == 0 {
            for (o, &v) in out.iter_mut().zip(&self.value) {
                *o = to_u8(v);
            }
        } else {
            let start = (rng.next() % slack as u64) as usize;
            let noise = &self.noise[start..start + self.value.len()];
            for ((o, &v), &e) in out.iter_mut().zip(&self.value).zip(noise) {
                *o = to_u8(v + e);
            }
        }
    }
}

/// The standard normal quantile (Acklam's rational approximation, relative error
/// below 1.2e-9), for the noise table.
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_gamma_cast_and_noise() {
        let mut out = [0u8; 6];
        let mut e = Encoder::new([1.0, 0.5, 1.0], 1.0, 0.0);
        e.encode_row(
            &[0.0, 1.0, 0.25, 2.0, -1.0, f32::NAN],
            &mut out,
            &mut WyRand::new(1),
        );
        assert_eq!(out, [0, 128, 64, 255, 0, 0]);
        // Every level within half a DN of the exact encoding, gamma 2.2.
        let mut e = Encoder::new([1.0; 3], 2.2, 0.0);
        for k in 0..=1000 {
            let v = k as f32 / 1000.0;
            e.encode_row(&[v, v, v, 0.0, 0.0, 0.0], &mut out, &mut WyRand::new(1));
            let exact = 255.0 * f64::from(v).powf(1.0 / 2.2);
            assert!(
                (f64::from(out[0]) - exact).abs() <= 0.75,
                "{v}: {} vs {exact}",
                out[0]
            );
        }
        let mut e = Encoder::new([1.0; 3], 1.0, 3.0);
        let row = vec![0.5f32; 3 * 4000];
        let mut out = vec![0u8; row.len()];
        e.encode_row(&row, &mut out, &mut WyRand::new(9));
        let mean = out.iter().map(|&v| f64::from(v)).sum::<f64>() / out.len() as f64;
        let var = out
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / out.len() as f64;
        assert!((mean - 127.5).abs() < 0.2, "{mean}");
        // Rounding adds 1/12 DN^2.
        assert!((var.sqrt() - 3.0).abs() < 0.15, "{}", var.sqrt());
    }

    #[test]
    fn quantiles_are_standard_normal() {
        assert!(normal_quantile(0.5).abs() < 1e-12);
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-5);
        assert!((normal_quantile(0.01) + 2.326348).abs() < 1e-5);
    }
}
