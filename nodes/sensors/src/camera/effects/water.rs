//! The water between the camera and what it sees, and the light that reaches the
//! seabed through it: per-channel transmission and backscatter by path length,
//! tabulated once per appearance; down-welling light by depth; the lamp.

use super::round_bits;
use crate::camera::appearance::Appearance;

/// Longest path drawn, m, when the water barely attenuates (clean water).
pub(in crate::camera) const FAR_CAP_M: f64 = 300.0;
/// Path lengths in the water table (a power of two: indices are masked).
pub(in crate::camera) const WATER_ENTRIES: usize = 4096;

/// [`WaterLut::seabed_table`]: one entry per path length, fixed size so a masked
/// index needs no bounds check.
pub(in crate::camera) type SeabedTable = [[f32; 9]; WATER_ENTRIES];

/// Transmission exp(-c d) and backscatter V (1 - exp(-c d)) per channel, tabulated
/// over path length d in [0, far_m]. Beyond `far_m` every channel transmits less
/// than 1/1024, so a pixel shows only the veiling light.
pub(in crate::camera) struct WaterLut {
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

    /// The same path lengths with the seabed's colour folded in, so a seabed pixel
    /// is `tex (K kept + L lamp) + V` per channel: [K_r, K_g, K_b, V_r, V_g, V_b,
    /// L_r, L_g, L_b] with K = albedo * diffuse light * T and L = albedo * T^2 (the
    /// lamp's light crosses the water twice).
    pub fn seabed_table(&self, albedo: [f32; 3], diffuse: [f32; 3]) -> Box<SeabedTable> {
        let entries: Vec<[f32; 9]> = self
            .entries
            .iter()
            .map(|e| {
                let mut out = [0.0; 9];
                for c in 0..3 {
                    out[c] = albedo[c] * diffuse[c] * e[c];
                    out[3 + c] = e[3 + c];
                    out[6 + c] = albedo[c] * e[c] * e[c];
                }
                out
            })
            .collect();
        entries
            .into_boxed_slice()
            .try_into()
            .unwrap_or_else(|_| Box::new([[0.0; 9]; WATER_ENTRIES]))
    }
}

/// Irradiance of a horizontal surface at the seabed from above, and the direction-free
/// part, per channel.
#[derive(Debug, Clone, Copy)]
pub(in crate::camera) struct Lights {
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
}
