//! Procedural sediment: a periodic tile of fractal value noise, precomputed once per
//! appearance with a mip chain, so the per-pixel cost is one byte lookup and the
//! distant seabed does not alias into edges that the reward's Canny would pick up.

use super::appearance::SeabedLook;
use super::effects::{round_bits, smooth};
use rand::{RngExt, SeedableRng};

/// Tile side, texels (a power of two: lookups wrap with a mask).
const SIZE_LOG2: usize = 9;
const SIZE: usize = 1 << SIZE_LOG2;
/// Storage for all levels (4/3 of the tile), rounded up to a power of two.
const STORAGE: usize = 1 << (2 * SIZE_LOG2 + 1);
/// Texels per cell of the coarsest octave.
const COARSE_CELL: usize = 16;
/// Mip levels: 512 down to 16 texels.
pub(super) const LEVELS: usize = 6;

/// The sediment tile and its mip chain, as albedo multipliers `offset + gain * v`.
pub(super) struct SedimentTexture {
    texels: Box<[u8; STORAGE]>,
    /// Where each mip level starts (for tests; lookups compute it).
    #[cfg_attr(not(test), allow(dead_code))]
    offsets: [usize; LEVELS],
    /// Side of a level-0 texel, m.
    pub texel_m: f64,
    /// Side of the whole tile, m (the pattern repeats with this period).
    pub tile_m: f64,
    pub offset: f32,
    pub gain: f32,
}

/// Sand ripples over the noise: crests along `ripple_direction_deg`, a whole
/// number of them across the tile (so the tile still wraps), with a gentle stoss
/// side and a steep lee side; `noise_peak` is the noise's largest possible value,
/// which `ripple_strength` is relative to.
fn add_ripples(field: &mut [f32], look: &SeabedLook, noise_peak: f32) {
    if look.ripple_wavelength_m <= 0.0 || look.ripple_strength <= 0.0 {
        return;
    }
    let tile_m = look.texture_scale_m / COARSE_CELL as f64 * SIZE as f64;
    let cycles = (tile_m / look.ripple_wavelength_m).round().max(1.0);
    // The wave vector is across the crests, in whole cycles per tile.
    let dir = look.ripple_direction_deg.to_radians();
    let (mut kx, ky) = ((-dir.sin() * cycles).round(), (dir.cos() * cycles).round());
    if kx == 0.0 && ky == 0.0 {
        kx = cycles;
    }
    let (kx, ky) = ((kx / SIZE as f64) as f32, (ky / SIZE as f64) as f32);
    let amplitude = look.ripple_strength as f32 * noise_peak;
    for (k, v) in field.iter_mut().enumerate() {
        let (x, y) = ((k % SIZE) as f32 + 0.5, (k / SIZE) as f32 + 0.5);
        let phase = kx * x + ky * y;
        let f = phase - phase.floor();
        let height = if f < 0.75 { f / 0.75 } else { (1.0 - f) / 0.25 };
        *v += amplitude * height;
    }
}

impl SedimentTexture {
    pub fn new(look: &SeabedLook, seed: u64) -> SedimentTexture {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x7365_6469_6d65_6e74);
        let mut field = vec![0.0f32; SIZE * SIZE];
        let mut amplitude = 1.0f32;
        for octave in 0..look.texture_octaves.clamp(1, 4) as usize {
            let cell = COARSE_CELL >> octave;
            let period = SIZE / cell;
            let lattice: Vec<f32> = (0..period * period).map(|_| rng.random::<f32>()).collect();
            for y in 0..SIZE {
                let (cy, fy) = (y / cell, smooth(((y % cell) as f32 + 0.5) / cell as f32));
                let (y0, y1) = (cy * period, ((cy + 1) % period) * period);
                for x in 0..SIZE {
                    let (cx, fx) = (x / cell, smooth(((x % cell) as f32 + 0.5) / cell as f32));
                    let x1 = (cx + 1) % period;
                    let top = lattice[y0 + cx] + (lattice[y0 + x1] - lattice[y0 + cx]) * fx;
                    let bottom = lattice[y1 + cx] + (lattice[y1 + x1] - lattice[y1 + cx]) * fx;
                    field[y * SIZE + x] += amplitude * (top + (bottom - top) * fy);
                }
            }
            amplitude *= 0.5;
        }
        add_ripples(&mut field, look, 2.0 * (1.0 - amplitude));
        let (lo, hi) = field
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let span = (hi - lo).max(1e-6);
        let mut texels: Vec<u8> = field
            .iter()
            .map(|v| ((v - lo) / span * 255.0 + 0.5) as u8)
            .collect();
        let mut offsets = [0; LEVELS];
        for level in 1..LEVELS {
            let (prev, side) = (offsets[level - 1], SIZE >> (level - 1));
            offsets[level] = texels.len();
            for y in (0..side).step_by(2) {
                for x in (0..side).step_by(2) {
                    let at =
                        |dx: usize, dy: usize| u32::from(texels[prev + (y + dy) * side + x + dx]);
                    let sum = at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1);
                    texels.push(((sum + 2) / 4) as u8);
                }
            }
        }
        // Padded to a power of two, in a fixed-size box, so a masked index needs no
        // bounds check.
        texels.resize(STORAGE, 128);
        let texels: Box<[u8; STORAGE]> = texels
            .into_boxed_slice()
            .try_into()
            .unwrap_or_else(|_| Box::new([128; STORAGE]));
        let contrast = look.texture_contrast as f32;
        let texel_m = look.texture_scale_m / COARSE_CELL as f64;
        SedimentTexture {
            texels,
            offsets,
            texel_m,
            tile_m: texel_m * SIZE as f64,
            offset: 1.0 - contrast,
            gain: 2.0 * contrast / 255.0,
        }
    }

    /// The storage index of the texel under level-0 texel coordinates (x, y) (any
    /// values, taken modulo the tile) in the mip level for a pixel footprint of
    /// sqrt(`ratio`) level-0 texels. Branch-free float and integer arithmetic, so a
    /// row of these vectorises.
    #[inline(always)]
    pub fn index(x: f32, y: f32, ratio: f32) -> u32 {
        let level = ((((ratio.to_bits() >> 23) as i32) - 127) >> 1).clamp(0, LEVELS as i32 - 1);
        // 2^-level, the level's side, and 4^(SIZE_LOG2 + 1 - level), all exact.
        let scale = f32::from_bits(((127 - level) as u32) << 23);
        let side = SIZE as f32 * scale;
        let quad = f32::from_bits(((127 + 2 * (SIZE_LOG2 as i32 + 1) - 2 * level) as u32) << 23);
        let mask = (round_bits(side) & LOW_BITS).wrapping_sub(1);
        let xi = round_bits(x * scale - 0.5) & mask;
        let yi = round_bits(y * scale - 0.5) & mask;
        // (i32 converts in one instruction; u32 does not.)
        let row = round_bits((yi as i32) as f32 * side) & LOW_BITS;
        // Levels before this one: sum of 4^(SIZE_LOG2 - k) = (4^(SIZE_LOG2+1) - quad) / 3,
        // exact after rounding (the product is within 0.02 of the integer).
        let offset = round_bits((FULL - quad) * (1.0 / 3.0)) & LOW_BITS;
        offset + row + xi
    }

    /// The albedo multiplier of the texel at storage `index`.
    #[inline(always)]
    pub fn texel(&self, index: u32) -> f32 {
        let v = self.texels[index as usize & (STORAGE - 1)];
        self.offset + self.gain * f32::from(v)
    }
}

/// The integer part that [`round_bits`] leaves in the low bits.
const LOW_BITS: u32 = (1 << 22) - 1;
/// 4^(SIZE_LOG2 + 1).
const FULL: f32 = (1u32 << (2 * (SIZE_LOG2 + 1))) as f32;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_wraps_spans_the_contrast_and_is_seeded() {
        let look = SeabedLook::default();
        let t = SedimentTexture::new(&look, 5);
        // Texel centres; ratio 4^level picks the level.
        let at = |x: i32, y: i32, level: i32| {
            let ratio = 4f32.powi(level);
            let s = (1 << level) as f32;
            t.texel(SedimentTexture::index(
                x as f32 * s + 0.5 * s,
                y as f32 * s + 0.5 * s,
                ratio,
            ))
        };
        assert_eq!(at(3, 7, 0), at(3 + 512, 7 - 1024, 0));
        assert_eq!(at(-1, 0, 2), at(127, 0, 2));
        // Every level's index stays inside its own level and matches the layout.
        for level in 0..LEVELS {
            let side = (SIZE >> level) as f32;
            for (x, y) in [(0.5f32, 0.5f32), (side - 0.5, side - 0.5), (3.5, 9.5)] {
                let s = (1 << level) as f32;
                let i = SedimentTexture::index(x * s, y * s, 4f32.powi(level as i32)) as usize;
                let expect = t.offsets[level] + (y as usize) * (SIZE >> level) + x as usize;
                assert_eq!(i, expect, "level {level} ({x}, {y})");
            }
        }
        // Coarser footprints than the last level stay on the last level.
        let last = SedimentTexture::index(0.5 * 32.0, 0.5 * 32.0, 1e12) as usize;
        assert_eq!(last, t.offsets[LEVELS - 1]);
        let values: Vec<f32> = (0..512).map(|x| at(x, 100, 0)).collect();
        let (lo, hi) = values
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let c = look.texture_contrast as f32;
        assert!(lo >= 1.0 - c - 1e-5 && hi <= 1.0 + c + 1e-5, "{lo} {hi}");
        assert!(hi - lo > 0.5 * c, "texture too flat: {lo} {hi}");
        assert!((t.tile_m - 16.0).abs() < 1e-9);
        let same = SedimentTexture::new(&look, 5);
        let other = SedimentTexture::new(&look, 6);
        assert_eq!(t.texels, same.texels);
        assert_ne!(t.texels, other.texels);
        let flat = SedimentTexture::new(
            &SeabedLook {
                texture_contrast: 0.0,
                ..look
            },
            5,
        );
        assert_eq!(flat.texel(1234), 1.0);
    }
}
