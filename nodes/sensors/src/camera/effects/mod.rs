//! What the water and the sensor do to the light, as tables built once per
//! appearance so a frame costs lookups and vector arithmetic: water and light
//! ([`water`]), marine snow ([`snow`]), the optics' blur ([`blur`]), the sensor's
//! encoding with noise ([`encode`]), and what the camera's hardware and link do to
//! the finished frame ([`degrade`]). Shared here: the cheap float and hash helpers
//! the per-pixel passes use.

pub(super) mod blur;
pub(super) mod degrade;
pub(super) mod encode;
pub(super) mod snow;
pub(super) mod water;

pub(super) use blur::{blur_column_row, blur_row, gaussian_kernel};
pub(super) use degrade::{Degrade, JPEG_MAX_PX};
pub(super) use encode::Encoder;
pub(super) use snow::{Blob, Snow};
pub(super) use water::{Lights, SeabedTable, WATER_ENTRIES, WaterLut};

/// max(a, b) as one `maxss`: `f32::max` also handles NaN, which costs a compare
/// and a blend in the per-pixel passes (b wins when either is NaN).
#[inline(always)]
pub(super) fn fast_max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// min(a, b) as one `minss` (b wins when either is NaN).
#[inline(always)]
pub(super) fn fast_min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// The smoothstep 3t^2 - 2t^3 of value-noise interpolation, for t in [0, 1].
#[inline(always)]
pub(super) fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// atan2(y, x) within 3e-4 rad (0.02 deg), without a libm call: the pipe surface's
/// coordinate round the circumference needs it for every pipe pixel.
#[inline(always)]
pub(super) fn fast_atan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let a = fast_min(ax, ay) / fast_max(fast_max(ax, ay), f32::MIN_POSITIVE);
    let s = a * a;
    let mut r = ((-0.046_496_473 * s + 0.159_314_22) * s - 0.327_622_77) * s * a + a;
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// Adding 1.5 * 2^23 to an f32 of magnitude below 2^22 leaves it rounded to an
/// integer in the low mantissa bits: a float-to-int conversion in two instructions,
/// exact modulo 2^22, for table indices and texel coordinates.
#[inline(always)]
pub(super) fn round_bits(v: f32) -> u32 {
    (v + 12_582_912.0).to_bits()
}

/// splitmix64: a cheap, well-mixed hash for seeds, cells and pixels.
#[inline(always)]
pub(super) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// wyrand: one multiply per 64 random bits, for the per-pixel noise.
pub(super) struct WyRand(u64);

impl WyRand {
    pub fn new(seed: u64) -> WyRand {
        WyRand(mix64(seed))
    }

    #[inline(always)]
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0xa076_1d64_78bd_642f);
        let t = u128::from(self.0) * u128::from(self.0 ^ 0xe703_7ed1_a0b4_28db);
        ((t >> 64) as u64) ^ (t as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_is_libm_s_within_3e_4() {
        let mut worst = 0.0f32;
        for k in 0..20_000 {
            let t = k as f32 / 20_000.0 * std::f32::consts::TAU;
            for r in [1e-3f32, 0.7, 1.0, 40.0] {
                let (y, x) = (r * t.sin(), r * t.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 3e-4, "worst error {worst} rad");
        assert_eq!(fast_atan2(0.0, 1.0), 0.0);
        assert!((fast_atan2(1.0, 0.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }
}
