//! What is on a real pipe's surface besides its coating colour: field-joint bands
//! where two pipe joints were welded and coated on the lay barge, bracelet anodes,
//! rope or cable wrapped round it, and patches of marine growth. Each is a pattern
//! in the pipe's own coordinates (along its centre line, and round its
//! circumference), so it stays put on the pipe as the vehicle moves, and each gives
//! the reward's edge detector the edges across and along the pipe that real
//! footage has. Every part is off by default.

use super::effects::{mix64, smooth};
use serde::{Deserialize, Serialize};

/// Bands round the pipe at a regular spacing along it (field joints, anodes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BandsLook {
    /// Distance between band centres along the pipe, m (0: no bands). Pipe joints
    /// are 12.2 m long; bracelet anodes sit every few joints.
    pub spacing_m: f64,
    /// Band width along the pipe, m.
    pub width_m: f64,
    /// Albedo of the band, linear RGB [0, 1].
    pub color_rgb: [f64; 3],
}

impl Default for BandsLook {
    fn default() -> BandsLook {
        BandsLook {
            spacing_m: 0.0,
            width_m: 0.4,
            color_rgb: [0.3, 0.3, 0.3],
        }
    }
}

/// A rope or cable wound round the pipe as a helix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WrapLook {
    /// Distance along the pipe of one turn, m (0: no wrapping).
    pub pitch_m: f64,
    /// Width of the rope along the pipe, m.
    pub width_m: f64,
    pub color_rgb: [f64; 3],
}

impl Default for WrapLook {
    fn default() -> WrapLook {
        WrapLook {
            pitch_m: 0.0,
            width_m: 0.05,
            color_rgb: [0.7, 0.6, 0.4],
        }
    }
}

/// Marine growth (weed, sponges, encrusting animals) in patches over the surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GrowthLook {
    /// Fraction of the surface covered, 0 to 1 (0: none).
    pub coverage: f64,
    /// Typical patch size, m.
    pub patch_m: f64,
    pub color_rgb: [f64; 3],
}

impl Default for GrowthLook {
    fn default() -> GrowthLook {
        GrowthLook {
            coverage: 0.0,
            patch_m: 0.4,
            color_rgb: [0.22, 0.28, 0.12],
        }
    }
}

/// Everything on the pipe's surface (`appearance.pipe.surface`, or a pipe colour
/// family's `surface`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipeSurface {
    pub joints: BandsLook,
    pub anodes: BandsLook,
    pub wrap: WrapLook,
    pub growth: GrowthLook,
}

impl PipeSurface {
    /// Whether any part is drawn.
    pub fn is_plain(&self) -> bool {
        self.joints.spacing_m <= 0.0
            && self.anodes.spacing_m <= 0.0
            && self.wrap.pitch_m <= 0.0
            && self.growth.coverage <= 0.0
    }
}

/// Bands as the shading uses them: band k covers along-pipe positions within
/// `half_width` of `(k + 0.5) spacing`.
#[derive(Debug, Clone, Copy)]
struct Bands {
    inv_spacing: f32,
    /// Half the width as a fraction of the spacing.
    half: f32,
    rgb: [f32; 3],
}

impl Bands {
    fn new(look: &BandsLook) -> Option<Bands> {
        (look.spacing_m > 0.0 && look.width_m > 0.0).then(|| Bands {
            inv_spacing: (1.0 / look.spacing_m) as f32,
            half: (0.5 * look.width_m / look.spacing_m) as f32,
            rgb: look.color_rgb.map(|v| v as f32),
        })
    }

    #[inline]
    fn covers(&self, along_m: f32) -> bool {
        let f = along_m * self.inv_spacing;
        (f - f.floor() - 0.5).abs() < self.half
    }
}

/// The pipe surface compiled for one frame's shading, for a pipe of one radius.
#[derive(Debug, Clone)]
pub(super) struct SurfacePattern {
    joints: Option<Bands>,
    anodes: Option<Bands>,
    /// Turns per metre along the pipe, and the rope's width as a fraction of a turn.
    wrap: Option<(f32, f32, [f32; 3])>,
    growth: Option<GrowthCover>,
}

/// The noise growth patches are cut from: smooth value noise over cells of about
/// `patch_m` in (along, round) coordinates, wrapping round the circumference and
/// repeating every [`PERIOD_CELLS`] cells along the pipe.
#[derive(Debug, Clone, Copy)]
struct GrowthNoise {
    inv_cell_along: f32,
    /// Cells round the circumference.
    cells_round: u32,
    seed: u64,
}

/// The width of a growth patch's soft edge, in noise units.
const GROWTH_EDGE: f32 = 0.06;

/// The growth pattern repeats every this many patch cells along the pipe (26 m for
/// 0.4 m patches: no repeat is seen in one view).
const PERIOD_CELLS: i64 = 64;

/// Table samples per patch cell, along and round (2.5 cm for 0.4 m patches, about
/// 2 px at 3 m).
const SAMPLES_PER_CELL: usize = 16;

/// The growth's cover fraction (the noise thresholded at the coverage's quantile,
/// with a soft edge) tabulated over one period, so a pipe pixel costs one lookup
/// instead of eight hashes (the renderer's pipe pixels would otherwise nearly
/// double a frame's time).
#[derive(Debug, Clone)]
struct GrowthCover {
    /// Cover in 0..=255, `along` samples per row, one row per round sample.
    table: Vec<u8>,
    along: usize,
    round: usize,
    samples_per_m: f32,
    rgb: [f32; 3],
}

impl GrowthCover {
    fn new(look: &GrowthLook, radius_m: f64, seed: u64) -> GrowthCover {
        let noise = GrowthNoise {
            inv_cell_along: (1.0 / look.patch_m) as f32,
            cells_round: (std::f64::consts::TAU * radius_m / look.patch_m)
                .round()
                .max(1.0) as u32,
            seed: mix64(seed ^ 0x6772_6f77_7468),
        };
        let threshold = noise.quantile(1.0 - look.coverage);
        let along = PERIOD_CELLS as usize * SAMPLES_PER_CELL;
        let round = noise.cells_round as usize * SAMPLES_PER_CELL;
        let cell = 1.0 / noise.inv_cell_along;
        let table = (0..round * along)
            .map(|k| {
                let a = ((k % along) as f32 + 0.5) / SAMPLES_PER_CELL as f32 * cell;
                let r = ((k / along) as f32 + 0.5) / round as f32 - 0.5;
                let cover = ((noise.noise(a, r) - threshold) / GROWTH_EDGE + 0.5).clamp(0.0, 1.0);
                (cover * 255.0).round() as u8
            })
            .collect();
        GrowthCover {
            table,
            along,
            round,
            samples_per_m: SAMPLES_PER_CELL as f32 * noise.inv_cell_along,
            rgb: look.color_rgb.map(|v| v as f32),
        }
    }

    /// The cover fraction at (along, round), nearest sample.
    #[inline]
    fn at(&self, along_m: f32, round: f32) -> f32 {
        let a = ((along_m * self.samples_per_m).floor() as i64).rem_euclid(self.along as i64);
        let r = (((round + 0.5) * self.round as f32).floor() as i64).rem_euclid(self.round as i64);
        let v = self
            .table
            .get(r as usize * self.along + a as usize)
            .copied()
            .unwrap_or(0);
        f32::from(v) * (1.0 / 255.0)
    }
}

impl SurfacePattern {
    /// The pattern of `surface` on a pipe of `radius_m`; None when it is plain.
    pub fn new(surface: &PipeSurface, radius_m: f64, seed: u64) -> Option<SurfacePattern> {
        if surface.is_plain() {
            return None;
        }
        let w = &surface.wrap;
        let g = &surface.growth;
        Some(SurfacePattern {
            joints: Bands::new(&surface.joints),
            anodes: Bands::new(&surface.anodes),
            wrap: (w.pitch_m > 0.0 && w.width_m > 0.0).then(|| {
                (
                    (1.0 / w.pitch_m) as f32,
                    (w.width_m / w.pitch_m).min(1.0) as f32,
                    w.color_rgb.map(|v| v as f32),
                )
            }),
            growth: (g.coverage > 0.0).then(|| GrowthCover::new(g, radius_m, seed)),
        })
    }

    /// Whether the albedo depends on where round the pipe a point is (wrapping and
    /// growth do; bands do not), so the renderer can skip computing it.
    pub fn needs_round(&self) -> bool {
        self.wrap.is_some() || self.growth.is_some()
    }

    /// The albedo at `along_m` along the centre line and `round` (the angle from the
    /// top of the pipe over a full turn, in [-1/2, 1/2]) of a pipe whose coating is
    /// `base`.
    #[inline]
    pub fn albedo(&self, base: [f32; 3], along_m: f32, round: f32) -> [f32; 3] {
        let mut rgb = base;
        if let Some(j) = &self.joints
            && j.covers(along_m)
        {
            rgb = j.rgb;
        }
        if let Some((turns_per_m, width, wrap_rgb)) = self.wrap {
            let u = along_m * turns_per_m - round;
            if u - u.floor() < width {
                rgb = wrap_rgb;
            }
        }
        if let Some(g) = &self.growth {
            let cover = g.at(along_m, round);
            for (v, &grown) in rgb.iter_mut().zip(&g.rgb) {
                *v += (grown - *v) * cover;
            }
        }
        // Anodes are kept clean (they are what an inspection looks at).
        if let Some(a) = &self.anodes
            && a.covers(along_m)
        {
            rgb = a.rgb;
        }
        rgb
    }
}

/// Noise samples the coverage threshold is measured on.
const THRESHOLD_SAMPLES: usize = 4096;

impl GrowthNoise {
    /// The noise level below which fraction `q` of the surface lies, measured on a
    /// grid over one period along the pipe (the noise's distribution has no closed
    /// form); 1 past the top, so a coverage of 0 covers nothing.
    fn quantile(&self, q: f64) -> f32 {
        if q >= 1.0 {
            return 1.01;
        }
        let side = (THRESHOLD_SAMPLES as f64).sqrt() as usize;
        let cell = 1.0 / self.inv_cell_along;
        let mut values: Vec<f32> = (0..side * side)
            .map(|k| {
                let along = (k % side) as f32 * PERIOD_CELLS as f32 * cell / side as f32 + 0.013;
                let round = (k / side) as f32 / side as f32 - 0.5 + 0.007;
                self.noise(along, round)
            })
            .collect();
        values.sort_by(f32::total_cmp);
        let at = ((values.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        values[at]
    }

    /// A lattice value in [0, 1) for cell (i, j) of octave `o` (i taken modulo the
    /// octave's period, so the pattern repeats every [`PERIOD_CELLS`] cells).
    #[inline]
    fn lattice(&self, i: i64, j: u32, o: u64) -> f32 {
        let i = i.rem_euclid(PERIOD_CELLS * (o >> 56) as i64);
        let h = mix64(self.seed ^ (i as u64).wrapping_mul(0x9e37_79b9) ^ (u64::from(j) << 40) ^ o);
        (h >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Value noise of two octaves (cells of the patch size and half of it), in [0, 1].
    fn noise(&self, along_m: f32, round: f32) -> f32 {
        let mut sum = 0.0;
        for (octave, weight) in [(1u32, 0.6f32), (2, 0.4)] {
            let x = along_m * self.inv_cell_along * octave as f32;
            let n = self.cells_round * octave;
            let y = (round + 0.5).rem_euclid(1.0) * n as f32;
            let (xi, yi) = (x.floor(), y.floor());
            let (fx, fy) = (smooth(x - xi), smooth(y - yi));
            let (i, j) = (xi as i64, (yi as u32) % n);
            let j1 = (j + 1) % n;
            let o = u64::from(octave) << 56;
            let top =
                self.lattice(i, j, o) + (self.lattice(i + 1, j, o) - self.lattice(i, j, o)) * fx;
            let bottom =
                self.lattice(i, j1, o) + (self.lattice(i + 1, j1, o) - self.lattice(i, j1, o)) * fx;
            sum += weight * (top + (bottom - top) * fy);
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rgb(v: f32) -> [f32; 3] {
        [v; 3]
    }

    #[test]
    fn a_plain_surface_has_no_pattern() {
        assert!(PipeSurface::default().is_plain());
        assert!(SurfacePattern::new(&PipeSurface::default(), 0.25, 1).is_none());
    }

    #[test]
    fn joints_and_anodes_are_bands_at_their_spacing() {
        let surface = PipeSurface {
            joints: BandsLook {
                spacing_m: 12.0,
                width_m: 0.5,
                color_rgb: [0.1; 3],
            },
            anodes: BandsLook {
                spacing_m: 36.0,
                width_m: 0.3,
                color_rgb: [0.9; 3],
            },
            ..PipeSurface::default()
        };
        let p = SurfacePattern::new(&surface, 0.25, 1).expect("patterned");
        let base = rgb(0.5);
        // Joint centres at 6, 18, 30 m: 0.25 m either side is the joint.
        assert_eq!(p.albedo(base, 6.2, 0.0), rgb(0.1));
        assert_eq!(p.albedo(base, 17.8, 0.3), rgb(0.1));
        assert_eq!(p.albedo(base, 6.3, 0.0), base);
        assert_eq!(p.albedo(base, 12.0, 0.0), base);
        // An anode (centre 18 m) on top of the joint there.
        assert_eq!(p.albedo(base, 18.1, 0.0), rgb(0.9));
        assert_eq!(p.albedo(base, 18.2, 0.0), rgb(0.1));
        // Negative positions (a joint extended past the start) repeat the pattern.
        assert_eq!(p.albedo(base, -6.1, 0.0), rgb(0.1));
    }

    #[test]
    fn the_wrap_is_a_helix() {
        let surface = PipeSurface {
            wrap: WrapLook {
                pitch_m: 0.5,
                width_m: 0.05,
                color_rgb: [0.8; 3],
            },
            ..PipeSurface::default()
        };
        let p = SurfacePattern::new(&surface, 0.25, 1).expect("patterned");
        let base = rgb(0.2);
        assert_eq!(p.albedo(base, 0.01, 0.0), rgb(0.8));
        assert_eq!(p.albedo(base, 0.1, 0.0), base);
        // A quarter turn round the pipe, the rope is a quarter pitch further along.
        assert_eq!(p.albedo(base, 0.125 + 0.01, 0.25), rgb(0.8));
        assert_eq!(p.albedo(base, 0.01, 0.25), base);
    }

    #[test]
    fn growth_covers_about_its_coverage_and_is_seeded() {
        for coverage in [0.2, 0.5, 0.8] {
            let surface = PipeSurface {
                growth: GrowthLook {
                    coverage,
                    patch_m: 0.4,
                    color_rgb: [0.0; 3],
                },
                ..PipeSurface::default()
            };
            let p = SurfacePattern::new(&surface, 0.25, 9).expect("patterned");
            let n = 200_000;
            let covered: f64 = (0..n)
                .map(|k| {
                    let along = (k % 1000) as f32 * 0.037;
                    let round = (k / 1000) as f32 / 200.0 - 0.5;
                    1.0 - f64::from(p.albedo(rgb(1.0), along, round)[0])
                })
                .sum::<f64>()
                / n as f64;
            assert!(
                (covered - coverage).abs() < 0.08,
                "coverage {coverage}: covered {covered}"
            );
            let q = SurfacePattern::new(&surface, 0.25, 10).expect("patterned");
            let differ = (0..1000).any(|k| {
                let along = k as f32 * 0.05;
                p.albedo(rgb(1.0), along, 0.1) != q.albedo(rgb(1.0), along, 0.1)
            });
            assert!(differ, "growth does not depend on the seed");
            // Round the circumference the pattern closes on itself.
            let top = p.albedo(rgb(1.0), 3.3, -0.5);
            let bottom = p.albedo(rgb(1.0), 3.3, 0.5);
            assert!((top[0] - bottom[0]).abs() < 1e-4, "{top:?} {bottom:?}");
        }
    }
}
