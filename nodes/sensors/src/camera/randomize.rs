//! Seeded domain randomisation of the appearance, one draw per episode, so a policy
//! trained in simulation does not overfit one water colour, light level, seabed or
//! pipe (the paper tests its policy on real pipeline images).
//!
//! Scales are drawn uniformly from `[lo, hi]` and multiply the scenario's value;
//! jitters `j` multiply each colour channel by a uniform draw from [1 - j, 1 + j].
//! The defaults change nothing.

use super::CameraError;
use super::appearance::Appearance;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// A closed interval `[lo, hi]` of a multiplier.
pub type Range = [f64; 2];

/// Ranges of the per-episode randomisation (`appearance.randomize`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Randomize {
    /// Multiplies `water.attenuation_per_m` and `backscatter.strength` together
    /// (murkier water is also hazier).
    pub turbidity_scale: Range,
    /// Per-channel jitter of `water.attenuation_per_m` (the water's hue).
    pub attenuation_color_jitter: f64,
    /// Per-channel jitter of `backscatter.color_rgb`.
    pub backscatter_color_jitter: f64,
    /// Per-channel jitter of `color_cast_rgb`.
    pub color_cast_jitter: f64,
    /// Multiplies every light (ambient, down-welling, lamp).
    pub light_scale: Range,
    /// Per-channel jitter of `seabed.color_rgb`.
    pub seabed_color_jitter: f64,
    /// Multiplies `seabed.texture_scale_m`.
    pub texture_scale: Range,
    /// Multiplies `seabed.texture_contrast` (capped at 1).
    pub texture_contrast_scale: Range,
    /// Multiplies `marine_snow.density_per_m3`.
    pub snow_density_scale: Range,
    /// Per-channel jitter of the drawn pipe colour (`pipe.color_gain_rgb`).
    pub pipe_color_jitter: f64,
    /// Multiplies the drawn pipe diameter (`pipe.diameter_scale`).
    pub pipe_diameter_scale: Range,
    /// Pipe colour families, one drawn per episode by weight for `pipe.color_rgb`
    /// (then jittered by `pipe_color_jitter`); none: the scenario's colour.
    pub pipe_colors: Vec<PipeColor>,
}

/// A family of pipe colours: concrete grey, black coating, yellow, rust...
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipeColor {
    /// What it is, for reports and held-out families ("concrete", "black").
    pub name: String,
    /// Linear RGB [0, 1].
    pub rgb: [f64; 3],
    /// Relative chance of being drawn (default 1).
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for Randomize {
    fn default() -> Randomize {
        Randomize {
            turbidity_scale: [1.0, 1.0],
            attenuation_color_jitter: 0.0,
            backscatter_color_jitter: 0.0,
            color_cast_jitter: 0.0,
            light_scale: [1.0, 1.0],
            seabed_color_jitter: 0.0,
            texture_scale: [1.0, 1.0],
            texture_contrast_scale: [1.0, 1.0],
            snow_density_scale: [1.0, 1.0],
            pipe_color_jitter: 0.0,
            pipe_diameter_scale: [1.0, 1.0],
            pipe_colors: Vec::new(),
        }
    }
}

impl Randomize {
    /// Ranges ordered and within [0, 10] (diameter and texture scales above 0),
    /// jitters within [0, 1]; the error names the key.
    pub fn validate(&self) -> Result<(), CameraError> {
        let name = |n: &str| format!("appearance.randomize.{n}");
        let ranges = [
            ("turbidity_scale", self.turbidity_scale, 0.0),
            ("light_scale", self.light_scale, 0.0),
            ("texture_scale", self.texture_scale, 0.05),
            ("texture_contrast_scale", self.texture_contrast_scale, 0.0),
            ("snow_density_scale", self.snow_density_scale, 0.0),
            ("pipe_diameter_scale", self.pipe_diameter_scale, 0.05),
        ];
        for (n, [lo, hi], min) in ranges {
            if !(lo.is_finite() && hi.is_finite() && min <= lo && lo <= hi && hi <= 10.0) {
                return Err(CameraError::invalid(
                    name(n),
                    format!("must be [lo, hi] with {min} <= lo <= hi <= 10, got [{lo}, {hi}]"),
                ));
            }
        }
        let jitters = [
            ("attenuation_color_jitter", self.attenuation_color_jitter),
            ("backscatter_color_jitter", self.backscatter_color_jitter),
            ("color_cast_jitter", self.color_cast_jitter),
            ("seabed_color_jitter", self.seabed_color_jitter),
            ("pipe_color_jitter", self.pipe_color_jitter),
        ];
        for (n, j) in jitters {
            if !(j.is_finite() && (0.0..=1.0).contains(&j)) {
                return Err(CameraError::invalid(
                    name(n),
                    format!("must be in [0, 1], got {j}"),
                ));
            }
        }
        for (i, c) in self.pipe_colors.iter().enumerate() {
            let key = name(&format!("pipe_colors[{i}] ({})", c.name));
            if !c.rgb.iter().all(|v| (0.0..=1.0).contains(v)) {
                let why = format!("rgb must be in [0, 1], got {:?}", c.rgb);
                return Err(CameraError::invalid(key, why));
            }
            if !(c.weight.is_finite() && c.weight > 0.0) {
                let why = format!("weight must be positive, got {}", c.weight);
                return Err(CameraError::invalid(key, why));
            }
        }
        Ok(())
    }
}

/// Decorrelates the appearance stream from other users of the same episode seed.
const STREAM: u64 = 0x6361_6d65_7261_0001;

impl Appearance {
    /// The look of one episode: this appearance with every randomised value drawn
    /// from `randomize` by `seed`, and a new texture / snow seed. The result has no
    /// randomisation left (`randomize` is the default), is valid, and is the same for
    /// the same seed. Pipe perturbations are in the result's `pipe` (see
    /// [`Appearance::pipe_spec`]).
    pub fn for_episode(&self, seed: u64) -> Appearance {
        let r = &self.randomize;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ STREAM);
        let mut scale = |[lo, hi]: Range| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        };
        let turbidity = scale(r.turbidity_scale);
        let light = scale(r.light_scale);
        let texture = scale(r.texture_scale);
        let contrast = scale(r.texture_contrast_scale);
        let snow = scale(r.snow_density_scale);
        let diameter = scale(r.pipe_diameter_scale);
        let mut jitter = |v: [f64; 3], j: f64, max: f64| -> [f64; 3] {
            v.map(|x| {
                let g = if j > 0.0 {
                    rng.random_range(1.0 - j..=1.0 + j)
                } else {
                    1.0
                };
                (x * g).clamp(0.0, max)
            })
        };
        let mut a = self.clone();
        a.water.attenuation_per_m = jitter(
            self.water.attenuation_per_m.map(|c| c * turbidity),
            r.attenuation_color_jitter,
            10.0,
        );
        a.backscatter.strength = (self.backscatter.strength * turbidity).min(10.0);
        a.backscatter.color_rgb =
            jitter(self.backscatter.color_rgb, r.backscatter_color_jitter, 1.0);
        a.color_cast_rgb = jitter(self.color_cast_rgb, r.color_cast_jitter, 10.0);
        let l = &mut a.light;
        l.ambient_rgb = l.ambient_rgb.map(|v| (v * light).min(100.0));
        l.surface_irradiance_rgb = l.surface_irradiance_rgb.map(|v| (v * light).min(100.0));
        l.lamp_intensity = (l.lamp_intensity * light).min(1000.0);
        a.seabed.color_rgb = jitter(self.seabed.color_rgb, r.seabed_color_jitter, 1.0);
        a.seabed.texture_scale_m = (self.seabed.texture_scale_m * texture).clamp(0.01, 100.0);
        a.seabed.texture_contrast = (self.seabed.texture_contrast * contrast).min(1.0);
        a.marine_snow.density_per_m3 = (self.marine_snow.density_per_m3 * snow).min(1000.0);
        a.pipe.color_gain_rgb = jitter(self.pipe.color_gain_rgb, r.pipe_color_jitter, 10.0);
        a.pipe.diameter_scale = (self.pipe.diameter_scale * diameter).clamp(1e-3, 10.0);
        a.seed = rng.random();
        // Drawn last, so appearances without families draw what they always did.
        if !r.pipe_colors.is_empty() {
            let total: f64 = r.pipe_colors.iter().map(|c| c.weight).sum();
            let mut pick = rng.random_range(0.0..total);
            let family = r.pipe_colors.iter().find(|c| {
                pick -= c.weight;
                pick < 0.0
            });
            a.pipe.color_rgb = Some(family.unwrap_or(&r.pipe_colors[0]).rgb);
        }
        a.randomize = Randomize::default();
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn randomised() -> Appearance {
        let text = "
randomize:
  turbidity_scale: [0.5, 2.0]
  attenuation_color_jitter: 0.2
  backscatter_color_jitter: 0.3
  color_cast_jitter: 0.05
  light_scale: [0.6, 1.4]
  seabed_color_jitter: 0.25
  texture_scale: [0.5, 2.0]
  texture_contrast_scale: [0.2, 1.5]
  snow_density_scale: [0.0, 3.0]
  pipe_color_jitter: 0.3
  pipe_diameter_scale: [0.8, 1.25]
";
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        Appearance::from_yaml(&value).expect("valid")
    }

    fn within(v: f64, base: f64, lo: f64, hi: f64) -> bool {
        v >= base * lo - 1e-12 && v <= base * hi + 1e-12
    }

    #[test]
    fn draws_stay_within_the_ranges() {
        let base = randomised();
        let mut seen_turbidity = (f64::INFINITY, 0.0f64);
        for seed in 0..300 {
            let a = base.for_episode(seed);
            a.validate().expect("valid draw");
            assert_eq!(a.randomize, Randomize::default());
            let t = a.backscatter.strength / base.backscatter.strength;
            assert!((0.5 - 1e-12..=2.0 + 1e-12).contains(&t), "turbidity {t}");
            seen_turbidity = (seen_turbidity.0.min(t), seen_turbidity.1.max(t));
            for c in 0..3 {
                let att = base.water.attenuation_per_m[c] * t;
                assert!(within(a.water.attenuation_per_m[c], att, 0.8, 1.2));
                let bs = base.backscatter.color_rgb[c];
                assert!(within(a.backscatter.color_rgb[c], bs, 0.7, 1.3));
                assert!(within(
                    a.color_cast_rgb[c],
                    base.color_cast_rgb[c],
                    0.95,
                    1.05
                ));
                let sb = base.seabed.color_rgb[c];
                assert!(within(a.seabed.color_rgb[c], sb, 0.75, 1.25));
                assert!(within(a.pipe.color_gain_rgb[c], 1.0, 0.7, 1.3));
                assert!(within(
                    a.light.ambient_rgb[c],
                    base.light.ambient_rgb[c],
                    0.6,
                    1.4
                ));
            }
            // One light scale for every light.
            let l = a.light.surface_irradiance_rgb[0] / base.light.surface_irradiance_rgb[0];
            let l2 = a.light.ambient_rgb[2] / base.light.ambient_rgb[2];
            assert!((l - l2).abs() < 1e-9);
            let s = &a.seabed;
            assert!(within(
                s.texture_scale_m,
                base.seabed.texture_scale_m,
                0.5,
                2.0
            ));
            assert!(within(
                s.texture_contrast,
                base.seabed.texture_contrast,
                0.2,
                1.5
            ));
            assert!(within(a.marine_snow.density_per_m3, 3.0, 0.0, 3.0));
            assert!(within(a.pipe.diameter_scale, 1.0, 0.8, 1.25));
        }
        // The draws spread over the range rather than sitting at one end.
        assert!(
            seen_turbidity.0 < 0.6 && seen_turbidity.1 > 1.9,
            "{seen_turbidity:?}"
        );
    }

    #[test]
    fn draws_are_seeded() {
        let base = randomised();
        assert_eq!(base.for_episode(7), base.for_episode(7));
        assert_ne!(base.for_episode(7), base.for_episode(8));
        assert_ne!(base.for_episode(7).seed, base.for_episode(8).seed);
    }

    #[test]
    fn no_ranges_change_nothing_but_the_seed() {
        let base = Appearance::default();
        let mut a = base.for_episode(3);
        assert_ne!(a.seed, base.seed);
        a.seed = base.seed;
        assert_eq!(a, base);
    }

    #[test]
    fn bad_ranges_name_the_key() {
        let field_of = |text: &str| {
            let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
            match Appearance::from_yaml(&value) {
                Err(CameraError::Invalid { field, .. }) => field,
                other => panic!("expected Invalid for {text}, got {other:?}"),
            }
        };
        assert_eq!(
            field_of("randomize: {light_scale: [1.5, 0.5]}"),
            "appearance.randomize.light_scale"
        );
        assert_eq!(
            field_of("randomize: {pipe_diameter_scale: [0, 1]}"),
            "appearance.randomize.pipe_diameter_scale"
        );
        assert_eq!(
            field_of("randomize: {seabed_color_jitter: 1.5}"),
            "appearance.randomize.seabed_color_jitter"
        );
    }

    #[test]
    fn pipe_colour_families_are_drawn_by_weight_after_every_other_draw() {
        let text = "
randomize:
  turbidity_scale: [0.5, 2.0]
  pipe_color_jitter: 0.1
  pipe_colors:
    - {name: concrete, rgb: [0.55, 0.55, 0.52], weight: 3}
    - {name: black, rgb: [0.05, 0.05, 0.05]}
";
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        let families = Appearance::from_yaml(&value).expect("valid");
        let mut without = families.clone();
        without.randomize.pipe_colors.clear();
        let mut concrete = 0;
        for seed in 0..2000 {
            let a = families.for_episode(seed);
            let rgb = a.pipe.color_rgb.expect("a family drawn");
            concrete += usize::from(rgb == [0.55, 0.55, 0.52]);
            assert!(rgb == [0.55, 0.55, 0.52] || rgb == [0.05, 0.05, 0.05]);
            // Every other draw is what the appearance without families draws.
            let mut b = without.for_episode(seed);
            assert_eq!(b.pipe.color_rgb, None);
            b.pipe.color_rgb = a.pipe.color_rgb;
            assert_eq!(a, b, "seed {seed}");
        }
        let share = concrete as f64 / 2000.0;
        assert!((share - 0.75).abs() < 0.04, "concrete drawn {share}");
    }

    #[test]
    fn a_bad_pipe_colour_family_is_named() {
        let text = "randomize: {pipe_colors: [{name: rust, rgb: [1.2, 0.4, 0.1]}]}";
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        match Appearance::from_yaml(&value) {
            Err(CameraError::Invalid { field, reason }) => {
                assert_eq!(field, "appearance.randomize.pipe_colors[0] (rust)");
                assert!(reason.contains("rgb must be in [0, 1]"), "{reason}");
            }
            other => panic!("expected Invalid, got {other:?}"),
        }
    }
}
