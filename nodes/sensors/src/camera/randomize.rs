//! Seeded domain randomisation of the appearance, one draw per episode, so a policy
//! trained in simulation does not overfit one water colour, light level, seabed or
//! pipe (the paper tests its policy on real pipeline images).
//!
//! Scales are drawn uniformly from `[lo, hi]` and multiply the scenario's value;
//! jitters `j` multiply each colour channel by a uniform draw from [1 - j, 1 + j];
//! the mount's angles are drawn from `[lo, hi]` deg and added.
//! The defaults change nothing.

use super::CameraError;
use super::appearance::{Appearance, LightLook, MAX_MOUNT_ERROR_DEG, SeabedLook};
use super::pipe_surface::PipeSurface;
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
    /// Seabed types (sand, mud, gravel, seagrass...), one drawn per episode by
    /// weight in place of `seabed` (then jittered and scaled as above); none: the
    /// scenario's seabed.
    pub seabed_types: Vec<SeabedType>,
    /// Lighting modes (sunlight, the vehicle's lamps at night...), one drawn per
    /// episode by weight in place of `light` (then scaled by `light_scale`); none:
    /// the scenario's light.
    pub light_modes: Vec<LightMode>,
    /// Multiplies `vignetting` (capped at 0.9).
    pub vignetting_scale: Range,
    /// Multiplies `degradation.resolution_scale` (capped at 1): cameras of lower
    /// resolution than the stream.
    pub resolution_scale: Range,
    /// `degradation.jpeg_quality` drawn uniformly from `[lo, hi]`, within
    /// [1, 100], in place of the scenario's (default: the scenario's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jpeg_quality: Option<[u8; 2]>,
    /// Added to `mount_error.pitch_deg`, deg: cameras that look steeper or
    /// shallower than the vehicle file says.
    pub mount_pitch_deg: Range,
    /// Added to `mount_error.roll_deg`, deg.
    pub mount_roll_deg: Range,
    /// Multiplies `fov_scale` (lenses of other fields of view).
    pub fov_scale: Range,
}

/// A family of pipe looks: concrete grey, black coating, yellow, rust...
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
    /// What is on this family's coating, in place of `pipe.surface` (default: the
    /// scenario's).
    #[serde(default)]
    pub surface: Option<PipeSurface>,
}

/// A type of seabed, drawn per episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeabedType {
    pub name: String,
    #[serde(default = "one")]
    pub weight: f64,
    /// The whole seabed look (keys as under `seabed`; unset ones take the defaults).
    pub seabed: SeabedLook,
}

/// A lighting mode, drawn per episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightMode {
    pub name: String,
    #[serde(default = "one")]
    pub weight: f64,
    /// The whole light (keys as under `light`; unset ones take the defaults).
    pub light: LightLook,
    /// Multiplies `backscatter.strength` (default 1): the veiling light is daylight
    /// scattered by the water, so a mode with less daylight has less of it (at night
    /// the open water beyond the lamps is black).
    #[serde(default = "one")]
    pub backscatter_scale: f64,
}

/// Anything drawn by weight.
trait Weighted {
    fn name(&self) -> &str;
    fn weight(&self) -> f64;
}

macro_rules! weighted {
    ($($t:ty),*) => {$(
        impl Weighted for $t {
            fn name(&self) -> &str {
                &self.name
            }
            fn weight(&self) -> f64 {
                self.weight
            }
        }
    )*};
}
weighted!(PipeColor, SeabedType, LightMode);

/// One of `items` drawn by weight (None when there are none); draws nothing then.
fn pick<'a, T: Weighted>(rng: &mut impl RngExt, items: &'a [T]) -> Option<&'a T> {
    let first = items.first()?;
    let total: f64 = items.iter().map(Weighted::weight).sum();
    let mut left = rng.random_range(0.0..total);
    Some(
        items
            .iter()
            .find(|c| {
                left -= c.weight();
                left < 0.0
            })
            .unwrap_or(first),
    )
}

/// A family's weight is positive; the error names the family.
fn check_weight<T: Weighted>(key: &str, i: usize, item: &T) -> Result<String, CameraError> {
    let key = format!("appearance.randomize.{key}[{i}] ({})", item.name());
    if item.weight().is_finite() && item.weight() > 0.0 {
        Ok(key)
    } else {
        let why = format!("weight must be positive, got {}", item.weight());
        Err(CameraError::invalid(key, why))
    }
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
            seabed_types: Vec::new(),
            light_modes: Vec::new(),
            vignetting_scale: [1.0, 1.0],
            resolution_scale: [1.0, 1.0],
            jpeg_quality: None,
            mount_pitch_deg: [0.0, 0.0],
            mount_roll_deg: [0.0, 0.0],
            fov_scale: [1.0, 1.0],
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
            ("vignetting_scale", self.vignetting_scale, 0.0),
            ("resolution_scale", self.resolution_scale, 0.05),
            ("fov_scale", self.fov_scale, 0.1),
        ];
        for (n, [lo, hi], min) in ranges {
            if !(lo.is_finite() && hi.is_finite() && min <= lo && lo <= hi && hi <= 10.0) {
                return Err(CameraError::invalid(
                    name(n),
                    format!("must be [lo, hi] with {min} <= lo <= hi <= 10, got [{lo}, {hi}]"),
                ));
            }
        }
        if let Some([lo, hi]) = self.jpeg_quality
            && !(1 <= lo && lo <= hi && hi <= 100)
        {
            return Err(CameraError::invalid(
                name("jpeg_quality"),
                format!("must be [lo, hi] with 1 <= lo <= hi <= 100, got [{lo}, {hi}]"),
            ));
        }
        let m = MAX_MOUNT_ERROR_DEG;
        for (n, [lo, hi]) in [
            ("mount_pitch_deg", self.mount_pitch_deg),
            ("mount_roll_deg", self.mount_roll_deg),
        ] {
            if !(lo.is_finite() && hi.is_finite() && -m <= lo && lo <= hi && hi <= m) {
                return Err(CameraError::invalid(
                    name(n),
                    format!("must be [lo, hi] deg with -{m} <= lo <= hi <= {m}, got [{lo}, {hi}]"),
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
            let key = check_weight("pipe_colors", i, c)?;
            if !c.rgb.iter().all(|v| (0.0..=1.0).contains(v)) {
                let why = format!("rgb must be in [0, 1], got {:?}", c.rgb);
                return Err(CameraError::invalid(key, why));
            }
            if let Some(surface) = &c.surface {
                let at = format!("randomize.pipe_colors[{i}].surface");
                surface.validate(&at)?;
            }
        }
        for (i, t) in self.seabed_types.iter().enumerate() {
            check_weight("seabed_types", i, t)?;
            t.seabed
                .validate(&format!("randomize.seabed_types[{i}].seabed"))?;
        }
        for (i, m) in self.light_modes.iter().enumerate() {
            let key = check_weight("light_modes", i, m)?;
            if !(m.backscatter_scale.is_finite() && (0.0..=10.0).contains(&m.backscatter_scale)) {
                let why = format!(
                    "backscatter_scale must be in [0, 10], got {}",
                    m.backscatter_scale
                );
                return Err(CameraError::invalid(key, why));
            }
            m.light
                .validate(&format!("randomize.light_modes[{i}].light"))?;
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
        let d = self.draw(seed);
        let jitter = |v: [f64; 3], g: [f64; 3], max: f64| -> [f64; 3] {
            std::array::from_fn(|c| (v[c] * g[c]).clamp(0.0, max))
        };
        let mut a = self.clone();
        a.water.attenuation_per_m = jitter(
            self.water.attenuation_per_m.map(|c| c * d.turbidity),
            d.attenuation_gain,
            10.0,
        );
        let veil = d.light_mode.map_or(1.0, |m| m.backscatter_scale);
        a.backscatter.strength = (self.backscatter.strength * d.turbidity * veil).min(10.0);
        a.backscatter.color_rgb = jitter(self.backscatter.color_rgb, d.backscatter_gain, 1.0);
        a.color_cast_rgb = jitter(self.color_cast_rgb, d.cast_gain, 10.0);
        a.vignetting = (self.vignetting * d.vignetting).min(0.9);
        if let Some(mode) = d.light_mode {
            a.light = mode.light.clone();
        }
        let l = &mut a.light;
        l.ambient_rgb = l.ambient_rgb.map(|v| (v * d.light).min(100.0));
        l.surface_irradiance_rgb = l.surface_irradiance_rgb.map(|v| (v * d.light).min(100.0));
        l.lamp_intensity = (l.lamp_intensity * d.light).min(1000.0);
        let seabed = d.seabed_type.map_or(&self.seabed, |t| &t.seabed);
        a.seabed = SeabedLook {
            color_rgb: jitter(seabed.color_rgb, d.seabed_gain, 1.0),
            texture_scale_m: (seabed.texture_scale_m * d.texture).clamp(0.01, 100.0),
            texture_contrast: (seabed.texture_contrast * d.contrast).min(1.0),
            ..seabed.clone()
        };
        a.marine_snow.density_per_m3 = (self.marine_snow.density_per_m3 * d.snow).min(1000.0);
        a.pipe.color_gain_rgb = jitter(self.pipe.color_gain_rgb, d.pipe_gain, 10.0);
        a.pipe.diameter_scale = (self.pipe.diameter_scale * d.diameter).clamp(1e-3, 10.0);
        a.seed = d.texture_seed;
        a.degradation.resolution_scale =
            (self.degradation.resolution_scale * d.resolution).min(1.0);
        if let Some(q) = d.jpeg_quality {
            a.degradation.jpeg_quality = q;
        }
        let tilt = |v: f64| v.clamp(-MAX_MOUNT_ERROR_DEG, MAX_MOUNT_ERROR_DEG);
        a.mount_error.pitch_deg = tilt(self.mount_error.pitch_deg + d.mount_pitch_deg);
        a.mount_error.roll_deg = tilt(self.mount_error.roll_deg + d.mount_roll_deg);
        a.fov_scale = (self.fov_scale * d.fov).clamp(0.1, 3.0);
        if let Some(family) = d.pipe_family {
            a.pipe.color_rgb = Some(family.rgb);
            if let Some(surface) = &family.surface {
                a.pipe.surface = surface.clone();
            }
        }
        a.randomize = Randomize::default();
        a
    }

    /// The names of the families the episode seeded `seed` draws (pipe, seabed,
    /// light; None where the scenario has no families of that kind), for reports.
    pub fn families(&self, seed: u64) -> [Option<&str>; 3] {
        let d = self.draw(seed);
        [
            d.pipe_family.map(|f| f.name.as_str()),
            d.seabed_type.map(|f| f.name.as_str()),
            d.light_mode.map(|f| f.name.as_str()),
        ]
    }

    /// Every random value of one episode's look. The draws keep the order they had
    /// before the seabed and light families, the vignetting, the degradation, the
    /// mount error and the lens existed, so appearances without them draw what they always did.
    fn draw(&self, seed: u64) -> Draws<'_> {
        let r = &self.randomize;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ STREAM);
        let scale = |rng: &mut rand_pcg::Pcg64Mcg, [lo, hi]: Range| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        };
        let gains = |rng: &mut rand_pcg::Pcg64Mcg, j: f64| -> [f64; 3] {
            std::array::from_fn(|_| {
                if j > 0.0 {
                    rng.random_range(1.0 - j..=1.0 + j)
                } else {
                    1.0
                }
            })
        };
        Draws {
            turbidity: scale(&mut rng, r.turbidity_scale),
            light: scale(&mut rng, r.light_scale),
            texture: scale(&mut rng, r.texture_scale),
            contrast: scale(&mut rng, r.texture_contrast_scale),
            snow: scale(&mut rng, r.snow_density_scale),
            diameter: scale(&mut rng, r.pipe_diameter_scale),
            attenuation_gain: gains(&mut rng, r.attenuation_color_jitter),
            backscatter_gain: gains(&mut rng, r.backscatter_color_jitter),
            cast_gain: gains(&mut rng, r.color_cast_jitter),
            seabed_gain: gains(&mut rng, r.seabed_color_jitter),
            pipe_gain: gains(&mut rng, r.pipe_color_jitter),
            texture_seed: rng.random(),
            pipe_family: pick(&mut rng, &r.pipe_colors),
            seabed_type: pick(&mut rng, &r.seabed_types),
            light_mode: pick(&mut rng, &r.light_modes),
            vignetting: scale(&mut rng, r.vignetting_scale),
            resolution: scale(&mut rng, r.resolution_scale),
            jpeg_quality: r.jpeg_quality.map(|[lo, hi]| rng.random_range(lo..=hi)),
            mount_pitch_deg: scale(&mut rng, r.mount_pitch_deg),
            mount_roll_deg: scale(&mut rng, r.mount_roll_deg),
            fov: scale(&mut rng, r.fov_scale),
        }
    }
}

/// One episode's draws (struct fields are evaluated in order, which fixes the
/// stream's order).
struct Draws<'a> {
    turbidity: f64,
    light: f64,
    texture: f64,
    contrast: f64,
    snow: f64,
    diameter: f64,
    attenuation_gain: [f64; 3],
    backscatter_gain: [f64; 3],
    cast_gain: [f64; 3],
    seabed_gain: [f64; 3],
    pipe_gain: [f64; 3],
    texture_seed: u64,
    pipe_family: Option<&'a PipeColor>,
    seabed_type: Option<&'a SeabedType>,
    light_mode: Option<&'a LightMode>,
    vignetting: f64,
    resolution: f64,
    jpeg_quality: Option<u8>,
    mount_pitch_deg: f64,
    mount_roll_deg: f64,
    fov: f64,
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
        assert_eq!(
            field_of("randomize: {resolution_scale: [0.01, 1]}"),
            "appearance.randomize.resolution_scale"
        );
        assert_eq!(
            field_of("randomize: {jpeg_quality: [0, 50]}"),
            "appearance.randomize.jpeg_quality"
        );
        assert_eq!(
            field_of("degradation: {resolution_scale: 1.5}"),
            "appearance.degradation.resolution_scale"
        );
        assert_eq!(
            field_of("degradation: {jpeg_quality: 101}"),
            "appearance.degradation.jpeg_quality"
        );
        assert_eq!(
            field_of("randomize: {mount_roll_deg: [-40, 0]}"),
            "appearance.randomize.mount_roll_deg"
        );
        assert_eq!(
            field_of("mount_error: {pitch_deg: 45}"),
            "appearance.mount_error.pitch_deg"
        );
        let value = serde_yaml_ng::from_str("degradation: {chroma_subsampling: '4:1:1'}").unwrap();
        let err = Appearance::from_yaml(&value).unwrap_err().to_string();
        assert!(err.contains("4:2:0") && err.contains("4:1:1"), "{err}");
    }

    #[test]
    fn the_camera_link_is_drawn_after_every_other_draw() {
        let base = randomised();
        let mut degraded = base.clone();
        degraded.degradation.resolution_scale = 0.8;
        degraded.randomize.resolution_scale = [0.25, 1.25];
        degraded.randomize.jpeg_quality = Some([20, 90]);
        let (mut small, mut qualities) = (0, std::collections::BTreeSet::new());
        for seed in 0..200 {
            let (a, mut b) = (base.for_episode(seed), degraded.for_episode(seed));
            let d = b.degradation.clone();
            assert!((0.2 - 1e-12..=1.0).contains(&d.resolution_scale), "{d:?}");
            assert!((20..=90).contains(&d.jpeg_quality), "{d:?}");
            small += usize::from(d.resolution_scale < 0.5);
            qualities.insert(d.jpeg_quality);
            b.degradation = a.degradation.clone();
            assert_eq!(a, b, "seed {seed}: the other draws changed");
        }
        assert!(small > 20 && qualities.len() > 40, "{small} {qualities:?}");
    }

    #[test]
    fn the_mount_error_and_the_lens_are_drawn_last() {
        let base = randomised();
        let mut tilted = base.clone();
        tilted.mount_error.pitch_deg = 5.0;
        tilted.randomize.mount_pitch_deg = [-10.0, 10.0];
        tilted.randomize.mount_roll_deg = [-5.0, 5.0];
        tilted.randomize.fov_scale = [0.8, 1.2];
        let (mut steeper, mut rolled_right) = (0, 0);
        for seed in 0..200 {
            let (a, mut b) = (base.for_episode(seed), tilted.for_episode(seed));
            let m = b.mount_error.clone();
            assert!((-5.0..=15.0).contains(&m.pitch_deg), "{m:?}");
            assert!((-5.0..=5.0).contains(&m.roll_deg), "{m:?}");
            steeper += usize::from(m.pitch_deg > 5.0);
            rolled_right += usize::from(m.roll_deg > 0.0);
            assert!((0.8..=1.2).contains(&b.fov_scale), "{}", b.fov_scale);
            b.mount_error = a.mount_error.clone();
            b.fov_scale = a.fov_scale;
            assert_eq!(a, b, "seed {seed}: the other draws changed");
        }
        assert!((70..130).contains(&steeper), "{steeper}");
        assert!((70..130).contains(&rolled_right), "{rolled_right}");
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
    fn seabed_types_and_light_modes_replace_the_scenario_s_then_are_scaled() {
        let text = "
randomize:
  light_scale: [0.5, 1.5]
  texture_scale: [0.5, 2.0]
  seabed_color_jitter: 0.1
  pipe_colors:
    - {name: concrete, rgb: [0.5, 0.5, 0.5], surface: {joints: {spacing_m: 12.2}}}
  seabed_types:
    - {name: mud, seabed: {color_rgb: [0.3, 0.28, 0.22], texture_contrast: 0.1}}
    - {name: rippled, weight: 3, seabed: {ripple_wavelength_m: 0.4}}
  light_modes:
    - {name: night, light: {surface_irradiance_rgb: [0, 0, 0], lamp_intensity: 4}}
";
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        let base = Appearance::from_yaml(&value).expect("valid");
        let mut rippled = 0;
        for seed in 0..400 {
            let a = base.for_episode(seed);
            a.validate().expect("valid draw");
            let [pipe, seabed, light] = base.families(seed);
            assert_eq!(pipe, Some("concrete"));
            assert_eq!(light, Some("night"));
            assert_eq!(a.pipe.surface.joints.spacing_m, 12.2);
            assert_eq!(a.light.surface_irradiance_rgb, [0.0; 3]);
            assert!((2.0..=6.0).contains(&a.light.lamp_intensity), "{a:?}");
            match seabed {
                Some("mud") => {
                    assert!(within(a.seabed.color_rgb[0], 0.3, 0.9, 1.1));
                    assert_eq!(a.seabed.texture_contrast, 0.1);
                    assert_eq!(a.seabed.ripple_wavelength_m, 0.0);
                }
                Some("rippled") => {
                    rippled += 1;
                    assert_eq!(a.seabed.ripple_wavelength_m, 0.4);
                    assert!(within(a.seabed.texture_scale_m, 0.5, 0.5, 2.0));
                }
                other => panic!("seed {seed}: {other:?}"),
            }
        }
        assert!(
            (270..=330).contains(&rippled),
            "rippled drawn {rippled} of 400"
        );
        // Without families there is nothing to name.
        assert_eq!(Appearance::default().families(3), [None, None, None]);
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
