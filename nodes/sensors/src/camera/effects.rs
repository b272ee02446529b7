//! What the water and the sensor do to the light, as tables built once per
//! appearance so a frame costs lookups: per-channel transmission and backscatter by
//! path length, marine snow, a separable Gaussian blur, and the output encoding
//! (colour cast, gamma, additive Gaussian noise, 8-bit quantisation).

use super::appearance::Appearance;
use super::projection::{CameraPose, Intrinsics};

/// Longest path drawn, m, when the water barely attenuates (clean water).
pub(super) const FAR_CAP_M: f64 = 300.0;
/// Path lengths in the water table (a power of two: indices are masked).
pub(super) const WATER_ENTRIES: usize = 4096;

/// Transmission exp(-c d) and backscatter V (1 - exp(-c d)) per channel, tabulated
/// over path length d in [0, far_m]. Beyond `far_m` every channel transmits less
/// than 1/1024, so a pixel shows only the veiling light.
pub(super) struct WaterLut {
    /// [T_r, T_g, T_b, V_r, V_g, V_b] per entry.
    entries: Vec<[f32; 6]>,
    entries_per_m: f32,
    pub far_m: f32,
    /// The veiling light: what open water shows.
    pub veil: [f32; 3],
}

impl WaterLut {
    pub fn new(appearance: &Appearance) -> WaterLut {
        let c = appearance.water.attenuation_per_m;
        let c_min = c.iter().copied().fold(f64::INFINITY, f64::min);
        let far_m = if c_min > 0.0 {
            ((1024.0f64).ln() / c_min).min(FAR_CAP_M)
        } else {
            FAR_CAP_M
        };
        let b = &appearance.backscatter;
        let veil = b.color_rgb.map(|v| v * b.strength);
        let step_m = far_m / (WATER_ENTRIES - 1) as f64;
        let entries = (0..WATER_ENTRIES)
            .map(|k| {
                let d = k as f64 * step_m;
                let t: [f64; 3] = std::array::from_fn(|ch| (-c[ch] * d).exp());
                [
                    t[0] as f32,
                    t[1] as f32,
                    t[2] as f32,
                    (veil[0] * (1.0 - t[0])) as f32,
                    (veil[1] * (1.0 - t[1])) as f32,
                    (veil[2] * (1.0 - t[2])) as f32,
                ]
            })
            .collect();
        WaterLut {
            entries,
            entries_per_m: (1.0 / step_m) as f32,
            far_m: far_m as f32,
            veil: veil.map(|v| v as f32),
        }
    }

    /// The entry for a path of `dist_m` in [0, far_m].
    #[inline(always)]
    pub fn at(&self, dist_m: f32) -> &[f32; 6] {
        self.entry(round_bits(dist_m * self.entries_per_m) & (WATER_ENTRIES as u32 - 1))
    }

    /// Entry `k` (rounded path length times [`WaterLut::entries_per_m`]).
    #[inline(always)]
    pub fn entry(&self, k: u32) -> &[f32; 6] {
        self.entries.get(k as usize).unwrap_or(&[0.0; 6])
    }

    pub fn entries_per_m(&self) -> f32 {
        self.entries_per_m
    }
}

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

/// Adding 1.5 * 2^23 to an f32 of magnitude below 2^22 leaves it rounded to an
/// integer in the low mantissa bits: a float-to-int conversion in two instructions,
/// exact modulo 2^22, for table indices and texel coordinates.
#[inline(always)]
pub(super) fn round_bits(v: f32) -> u32 {
    (v + 12_582_912.0).to_bits()
}

/// Irradiance of a horizontal surface at the seabed from above, and the direction-free
/// part, per channel.
#[derive(Debug, Clone, Copy)]
pub(super) struct Lights {
    pub ambient: [f32; 3],
    pub downwelling: [f32; 3],
    pub lamp: f32,
    /// tan of the lamp beam's standard deviation off the optical axis.
    pub beam_tan: f32,
}

impl Lights {
    pub fn new(appearance: &Appearance, depth_m: f64) -> Lights {
        let l = &appearance.light;
        Lights {
            ambient: l.ambient_rgb.map(|v| v as f32),
            downwelling: std::array::from_fn(|c| {
                (l.surface_irradiance_rgb[c]
                    * (-l.downwelling_attenuation_per_m[c] * depth_m).exp()) as f32
            }),
            lamp: l.lamp_intensity as f32,
            beam_tan: l.lamp_beam_deg.min(89.0).to_radians().tan() as f32,
        }
    }
}

/// Largest drawn marine snow particle, px.
const MAX_SNOW_RADIUS_PX: f64 = 4.0;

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

/// Marine snow fixed in the world: 1 m cells, each with a seeded handful of particles
/// (see [`super::MarineSnowLook`]), drawn as soft discs over the rendered radiance.
/// Particles hide nothing behind them and are hidden only by the seabed plane.
pub(super) struct Snow {
    density_per_m3: f64,
    size_m: f64,
    brightness: f32,
    max_range_m: f64,
    seed: u64,
}

impl Snow {
    pub fn new(appearance: &Appearance) -> Snow {
        let s = &appearance.marine_snow;
        Snow {
            density_per_m3: s.density_per_m3,
            size_m: s.size_m,
            brightness: s.brightness as f32,
            max_range_m: s.max_range_m,
            seed: mix64(appearance.seed ^ 0x736e_6f77),
        }
    }

    /// The particles in view from `pose`, as image blobs sorted by their top row.
    pub fn blobs(
        &self,
        out: &mut Vec<Blob>,
        k: &Intrinsics,
        pose: &CameraPose,
        seabed_z_m: f64,
        lights: &Lights,
        water: &WaterLut,
    ) {
        out.clear();
        if self.density_per_m3 <= 0.0 {
            return;
        }
        let (w, h) = (f64::from(k.width), f64::from(k.height));
        let o = pose.origin_enu;
        let r = self.max_range_m;
        let cells = |c: f64| ((c - r).floor() as i64, (c + r).floor() as i64);
        let ((x0, x1), (y0, y1), (z0, z1)) = (cells(o.x), cells(o.y), cells(o.z));
        let z0 = z0.max(seabed_z_m.floor() as i64);
        let per_cell = self.density_per_m3.min(64.0);
        let whole = per_cell.floor() as u64;
        let frac = per_cell - per_cell.floor();
        let unit = |bits: u64| (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let light: [f32; 3] = std::array::from_fn(|c| lights.ambient[c] + lights.downwelling[c]);
        // A cell is skipped when its bounding sphere is outside the view frustum.
        let cell_radius = 0.5 * 3f64.sqrt();
        let (tx, ty) = (k.cx_px / k.fx_px, k.cy_px / k.fy_px);
        let (sx, sy) = ((1.0 + tx * tx).sqrt(), (1.0 + ty * ty).sqrt());
        let outside = |c: &nalgebra::Vector3<f64>| {
            let q = pose.to_optical(c);
            q.norm() > r + cell_radius
                || (q.x.abs() - tx * q.z) / sx > cell_radius
                || (q.y.abs() - ty * q.z) / sy > cell_radius
        };
        for cz in z0..=z1 {
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    let centre =
                        nalgebra::Vector3::new(cx as f64, cy as f64, cz as f64).add_scalar(0.5);
                    if outside(&centre) {
                        continue;
                    }
                    let cell_hash = mix64(
                        self.seed ^ mix64((cx as u64) ^ mix64((cy as u64) ^ mix64(cz as u64))),
                    );
                    let count = whole + u64::from(unit(cell_hash) < frac);
                    for n in 0..count {
                        let h1 = mix64(cell_hash ^ (n + 1));
                        let h2 = mix64(h1);
                        let p = nalgebra::Vector3::new(
                            cx as f64 + unit(h1),
                            cy as f64 + unit(h2),
                            cz as f64 + unit(mix64(h2)),
                        );
                        if p.z <= seabed_z_m {
                            continue;
                        }
                        let q = pose.to_optical(&p);
                        let dist = q.norm();
                        if q.z < 0.1 || dist > r {
                            continue;
                        }
                        let Some(uv) = k.project(&q) else { continue };
                        let size = self.size_m * (0.5 + unit(h2.rotate_left(17)));
                        let radius_px = (k.fx_px * size / q.z).min(MAX_SNOW_RADIUS_PX);
                        // A soft blob (out of focus, blurred by the water); sub-pixel
                        // particles cover a fraction of a pixel.
                        let extent = radius_px.max(0.5) + 0.5;
                        if uv.x + extent < 0.0
                            || uv.x - extent > w
                            || uv.y + extent < 0.0
                            || uv.y - extent > h
                        {
                            continue;
                        }
                        let e = water.at(dist as f32);
                        let off_axis = ((q.x * q.x + q.y * q.y) / (q.z * q.z)) as f32;
                        let beam = (-off_axis / (2.0 * lights.beam_tan * lights.beam_tan)).exp();
                        let lamp = lights.lamp * beam / (dist * dist) as f32;
                        out.push(Blob {
                            top: (uv.y - extent).floor().max(0.0) as usize,
                            bottom: ((uv.y + extent).ceil().max(0.0) as usize)
                                .min(k.height as usize),
                            u: uv.x as f32,
                            v: uv.y as f32,
                            extent: extent as f32,
                            peak: (std::f64::consts::PI * radius_px * radius_px).min(0.9) as f32,
                            rgb: std::array::from_fn(|c| {
                                self.brightness * (light[c] + lamp * e[c]) * e[c] + e[3 + c]
                            }),
                        });
                    }
                }
            }
        }
        out.sort_by_key(|b| b.top);
    }
}

/// One marine snow particle in the image: a soft disc blended over the radiance.
#[derive(Debug, Clone, Copy)]
pub(super) struct Blob {
    /// Rows [top, bottom) it may touch.
    top: usize,
    bottom: usize,
    /// Centre, corner-origin px.
    u: f32,
    v: f32,
    /// Radius where the blob fades out, px.
    extent: f32,
    /// Opacity at the centre.
    peak: f32,
    rgb: [f32; 3],
}

impl Blob {
    /// Blends the blobs touching row `j` into `row` (rgb); `start` is the first blob
    /// that may still touch this or a later row (blobs are sorted by top row and span
    /// at most 2 (MAX_SNOW_RADIUS_PX + 1) + 1 rows).
    pub fn apply_row(blobs: &[Blob], start: &mut usize, j: usize, row: &mut [f32]) {
        let span = 2 * (MAX_SNOW_RADIUS_PX as usize + 1) + 1;
        while blobs.get(*start).is_some_and(|b| b.top + span < j) {
            *start += 1;
        }
        let width = row.len() / 3;
        let y = j as f32 + 0.5;
        for b in blobs.get(*start..).unwrap_or(&[]) {
            if b.top > j {
                break;
            }
            if j >= b.bottom {
                continue;
            }
            let dv = y - b.v;
            let x0 = (b.u - b.extent).floor().max(0.0) as usize;
            let x1 = ((b.u + b.extent).ceil().max(0.0) as usize).min(width);
            for i in x0..x1 {
                let du = i as f32 + 0.5 - b.u;
                let fall = 1.0 - (du * du + dv * dv) / (b.extent * b.extent);
                if fall <= 0.0 {
                    continue;
                }
                let alpha = b.peak * fall.sqrt();
                if let Some(px) = row.get_mut(3 * i..3 * i + 3) {
                    for (v, target) in px.iter_mut().zip(b.rgb) {
                        *v += alpha * (target - *v);
                    }
                }
            }
        }
    }
}

/// Largest blur kernel radius, px.
const MAX_BLUR_RADIUS: usize = 6;

/// A normalised, symmetric Gaussian kernel of radius ceil(2 sigma - 1/2) px (1 to 6:
/// the taps beyond it weigh under 2% of the centre); empty when sigma is 0 (blur
/// off).
pub(super) fn gaussian_kernel(sigma_px: f64) -> Vec<f32> {
    if sigma_px <= 0.0 {
        return Vec::new();
    }
    let radius = ((2.0 * sigma_px - 0.5).ceil() as i64).clamp(1, MAX_BLUR_RADIUS as i64);
    let w: Vec<f64> = (-radius..=radius)
        .map(|x| (-(x * x) as f64 / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|v| (v / sum) as f32).collect()
}

/// `dst[i] = w[0] centre[i] + sum_k w[k] (before[k][i] + after[k][i])`, in fixed
/// blocks the compiler vectorises with the accumulator in registers.
fn symmetric_taps(dst: &mut [f32], centre: &[f32], pairs: &[(&[f32], &[f32])], half: &[f32]) {
    const BLOCK: usize = 16;
    let w0 = half.first().copied().unwrap_or(1.0);
    let n = dst.len().min(centre.len());
    let full = n - n % BLOCK;
    for start in (0..full).step_by(BLOCK) {
        let block = start..start + BLOCK;
        let mut acc = [0.0f32; BLOCK];
        for (a, &v) in acc.iter_mut().zip(&centre[block.clone()]) {
            *a = w0 * v;
        }
        for ((before, after), &w) in pairs.iter().zip(&half[1..]) {
            let (b, f) = (&before[block.clone()], &after[block.clone()]);
            for ((a, &x), &y) in acc.iter_mut().zip(b).zip(f) {
                *a += w * (x + y);
            }
        }
        for (d, a) in dst[block].iter_mut().zip(acc) {
            *d = a;
        }
    }
    for i in full..n {
        let mut acc = w0 * centre[i];
        for ((before, after), &w) in pairs.iter().zip(&half[1..]) {
            acc += w * (before[i] + after[i]);
        }
        dst[i] = acc;
    }
}

/// Horizontal pass of the separable blur over one rgb row: `dst` = `src` * kernel,
/// edges clamped.
pub(super) fn blur_row(src: &[f32], dst: &mut [f32], width: usize, kernel: &[f32]) {
    let radius = kernel.len() / 2;
    let row_len = 3 * width;
    let clamped = |x: usize, k: usize| (x + k).saturating_sub(radius).min(width - 1);
    let edge = |dst: &mut [f32], x: usize| {
        for c in 0..3 {
            let taps = kernel.iter().enumerate();
            let v = taps
                .map(|(k, w)| w * src.get(3 * clamped(x, k) + c).copied().unwrap_or(0.0))
                .sum();
            if let Some(d) = dst.get_mut(3 * x + c) {
                *d = v;
            }
        }
    };
    if width <= 2 * radius || src.len() < row_len || dst.len() < row_len {
        for x in 0..width {
            edge(dst, x);
        }
        return;
    }
    let (lo, hi) = (3 * radius, row_len - 3 * radius);
    let half = &kernel[radius..];
    let mut pairs: [(&[f32], &[f32]); MAX_BLUR_RADIUS] = [(&[], &[]); MAX_BLUR_RADIUS];
    for (k, pair) in pairs.iter_mut().enumerate().take(radius) {
        let o = 3 * (k + 1);
        *pair = (&src[lo - o..hi - o], &src[lo + o..hi + o]);
    }
    symmetric_taps(&mut dst[lo..hi], &src[lo..hi], &pairs[..radius], half);
    for x in (0..radius).chain(width - radius..width) {
        edge(dst, x);
    }
}

/// Vertical pass of the blur for output row `y`: `dst` = column-wise kernel over the
/// rows around y (edges clamped), image row r being held in slot r mod `slots` of
/// `src`.
pub(super) fn blur_column_row(
    src: &[f32],
    dst: &mut [f32],
    y: usize,
    height: usize,
    slots: usize,
    kernel: &[f32],
) {
    let row_len = dst.len();
    let radius = kernel.len() / 2;
    let row = |r: usize| {
        let slot = r % slots.max(1);
        src.get(slot * row_len..(slot + 1) * row_len).unwrap_or(&[])
    };
    let centre = row(y);
    let mut pairs: [(&[f32], &[f32]); MAX_BLUR_RADIUS] = [(&[], &[]); MAX_BLUR_RADIUS];
    for (k, pair) in pairs.iter_mut().enumerate().take(radius) {
        *pair = (
            row(y.saturating_sub(k + 1)),
            row((y + k + 1).min(height - 1)),
        );
    }
    let pairs = &pairs[..radius.min(MAX_BLUR_RADIUS)];
    if centre.len() < row_len
        || pairs
            .iter()
            .any(|(a, b)| a.len() < row_len || b.len() < row_len)
    {
        dst.fill(0.0);
        return;
    }
    symmetric_taps(dst, centre, pairs, &kernel[radius..]);
}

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
pub(super) struct Encoder {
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
    fn water_table_matches_beer_lambert() {
        let a = Appearance::default();
        let lut = WaterLut::new(&a);
        let c = a.water.attenuation_per_m;
        let veil = a.backscatter.color_rgb;
        for d in [0.0f32, 1.0, 4.0, 12.5] {
            let e = lut.at(d);
            for ch in 0..3 {
                let t = (-c[ch] * f64::from(d)).exp();
                assert!((f64::from(e[ch]) - t).abs() < 2e-3, "d {d} ch {ch}");
                assert!((f64::from(e[3 + ch]) - veil[ch] * (1.0 - t)).abs() < 2e-3);
            }
        }
        let expected_far = (1024.0f64).ln() / 0.09;
        assert!((f64::from(lut.far_m) - expected_far).abs() < 1e-3);
        let clean = WaterLut::new(&Appearance::clean());
        assert_eq!(clean.at(100.0), &[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(clean.far_m, FAR_CAP_M as f32);
    }

    #[test]
    fn kernel_and_blur_preserve_flat_fields() {
        assert!(gaussian_kernel(0.0).is_empty());
        assert_eq!(gaussian_kernel(0.7).len(), 3);
        let k = gaussian_kernel(1.0);
        assert_eq!(k.len(), 5);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(k[2] > k[1] && k[1] > k[0] && (k[1] - k[3]).abs() < 1e-9);
        let (w, h) = (7, 3);
        let flat = vec![0.25f32; 3 * w * h];
        let mut tmp = vec![0.0; flat.len()];
        for (src, dst) in flat.chunks_exact(3 * w).zip(tmp.chunks_exact_mut(3 * w)) {
            blur_row(src, dst, w, &k);
        }
        assert!(tmp.iter().all(|v| (v - 0.25).abs() < 1e-6));
        let mut row = vec![0.0; 3 * w];
        blur_column_row(&tmp, &mut row, 0, h, h, &k);
        assert!(row.iter().all(|v| (v - 0.25).abs() < 1e-6));
        // An impulse spreads symmetrically and keeps its energy.
        let mut impulse = vec![0.0f32; 3 * 20];
        impulse[3 * 10 + 1] = 1.0;
        let mut out = vec![0.0; impulse.len()];
        blur_row(&impulse, &mut out, 20, &k);
        assert!((out[3 * 9 + 1] - out[3 * 11 + 1]).abs() < 1e-7);
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(out[3 * 10], 0.0);
    }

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
