//! How the world looks to the camera: the scenario's `appearance` mapping. Every key
//! is optional; the defaults are moderately clear coastal water at 8 m in daylight.
//! Each effect has a parameter that switches it off, and [`Appearance::clean`] has
//! them all off (flat light, no water, no texture, no snow) for tests.

use super::CameraError;
use super::pipe_surface::PipeSurface;
use super::randomize::Randomize;
use auv_sim::scenario::PipeSpec;
use serde::{Deserialize, Serialize};

/// The water column between the camera and what it sees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterLook {
    /// Beam attenuation coefficient c per channel (R, G, B), 1/m: radiance from a
    /// surface d metres away is scaled by exp(-c d). Red is absorbed fastest
    /// (default [0.40, 0.12, 0.09]; zeros switch attenuation off).
    pub attenuation_per_m: [f64; 3],
}

impl Default for WaterLook {
    fn default() -> WaterLook {
        WaterLook {
            attenuation_per_m: [0.40, 0.12, 0.09],
        }
    }
}

/// Backscatter (veiling light): light scattered into the line of sight by the water
/// itself, which a pixel approaches as the path lengthens, and what a ray that
/// meets nothing (above the horizon, or beyond visibility) shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BackscatterLook {
    /// Colour of the veiling light at infinite distance, linear RGB [0, 1]
    /// (default [0.06, 0.24, 0.30], blue-green).
    pub color_rgb: [f64; 3],
    /// Multiplier of `color_rgb` (default 1; 0 switches backscatter off and the open
    /// water is black).
    pub strength: f64,
}

impl Default for BackscatterLook {
    fn default() -> BackscatterLook {
        BackscatterLook {
            color_rgb: [0.06, 0.24, 0.30],
            strength: 1.0,
        }
    }
}

/// Illumination of the seabed and the pipe, linear irradiance units where 1 lights
/// a white Lambertian surface to full scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightLook {
    /// Direction-free light, per channel (default [0.12, 0.14, 0.15]).
    pub ambient_rgb: [f64; 3],
    /// Down-welling sunlight just below the surface, per channel (default [1, 1, 1];
    /// zeros switch it off). It falls from straight above.
    pub surface_irradiance_rgb: [f64; 3],
    /// Diffuse attenuation K_d of the down-welling light with depth, per channel, 1/m:
    /// at depth D it is `surface_irradiance_rgb * exp(-K_d D)`
    /// (default [0.25, 0.07, 0.05]).
    pub downwelling_attenuation_per_m: [f64; 3],
    /// Vehicle lamp beside the camera, irradiance at 1 m on its axis (default 0: off).
    /// It falls off with 1/d^2 and the water's attenuation on the way out.
    pub lamp_intensity: f64,
    /// Lamp beam: Gaussian fall-off with this standard deviation off the optical axis,
    /// degrees (default 30).
    pub lamp_beam_deg: f64,
    /// How much of the sky the pipe hides from the seabed beside it (ambient
    /// occlusion: a soft contact shadow out to 4 radii), 0 to 1 (default 1; 0
    /// switches it off).
    pub pipe_occlusion: f64,
}

impl Default for LightLook {
    fn default() -> LightLook {
        LightLook {
            ambient_rgb: [0.12, 0.14, 0.15],
            surface_irradiance_rgb: [1.0, 1.0, 1.0],
            downwelling_attenuation_per_m: [0.25, 0.07, 0.05],
            lamp_intensity: 0.0,
            lamp_beam_deg: 30.0,
            pipe_occlusion: 1.0,
        }
    }
}

/// The seabed: a base colour modulated by procedural sediment (fractal value noise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SeabedLook {
    /// Mean albedo, linear RGB [0, 1] (default [0.55, 0.50, 0.40], sand).
    pub color_rgb: [f64; 3],
    /// Size of the largest sediment features, m (default 0.5); the texture repeats
    /// every 32 of them.
    pub texture_scale_m: f64,
    /// Albedo varies within +/- this fraction of the mean (default 0.35; 0 switches
    /// the texture off).
    pub texture_contrast: f64,
    /// Noise octaves, each half the size of the previous (default 4, 1 to 4).
    pub texture_octaves: u32,
    /// Sand ripples: crest-to-crest distance, m (default 0: none). Rounded so a whole
    /// number of ripples fits the texture's tile.
    pub ripple_wavelength_m: f64,
    /// Weight of the ripples against the sediment noise (default 0.6; 1 is equal).
    pub ripple_strength: f64,
    /// Direction the crests run in, degrees anticlockwise from east (default 0).
    pub ripple_direction_deg: f64,
}

impl Default for SeabedLook {
    fn default() -> SeabedLook {
        SeabedLook {
            color_rgb: [0.55, 0.50, 0.40],
            texture_scale_m: 0.5,
            texture_contrast: 0.35,
            texture_octaves: 4,
            ripple_wavelength_m: 0.0,
            ripple_strength: 0.6,
            ripple_direction_deg: 0.0,
        }
    }
}

/// Marine snow: organic particles suspended near the camera, lit by the ambient
/// light and the lamp. They are fixed in the world (seeded by [`Appearance::seed`]),
/// so they show parallax as the vehicle moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MarineSnowLook {
    /// Mean particles per cubic metre (default 3; 0 switches snow off).
    pub density_per_m3: f64,
    /// Mean particle radius, m (default 0.004; each varies 0.5x to 1.5x).
    pub size_m: f64,
    /// Particle albedo (default 0.8).
    pub brightness: f64,
    /// Particles are drawn up to this distance from the camera, m (default 3).
    pub max_range_m: f64,
}

impl Default for MarineSnowLook {
    fn default() -> MarineSnowLook {
        MarineSnowLook {
            density_per_m3: 3.0,
            size_m: 0.004,
            brightness: 0.8,
            max_range_m: 3.0,
        }
    }
}

/// How the scenario's pipe is drawn, relative to its `PipeSpec` (which stays the
/// truth for rewards): the per-episode randomisation writes here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipeLook {
    /// Drawn diameter over the scenario's diameter (default 1).
    pub diameter_scale: f64,
    /// The pipe's colour in place of the scenario's, linear RGB [0, 1] (default: the
    /// scenario's; `randomize.pipe_colors` draws one per episode).
    pub color_rgb: Option<[f64; 3]>,
    /// Per-channel gain on the pipe colour, result clamped to [0, 1] (default
    /// [1, 1, 1]).
    pub color_gain_rgb: [f64; 3],
    /// Field joints, anodes, wrapping and growth on the coating (default: none).
    pub surface: PipeSurface,
}

impl Default for PipeLook {
    fn default() -> PipeLook {
        PipeLook {
            diameter_scale: 1.0,
            color_rgb: None,
            color_gain_rgb: [1.0; 3],
            surface: PipeSurface::default(),
        }
    }
}

/// How colour is sampled on the camera's link (`degradation.chroma_subsampling`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Chroma {
    /// Colour at every pixel (the default).
    #[default]
    #[serde(rename = "4:4:4")]
    Full,
    /// Colour at every second column, as broadcast video and many JPEG writers.
    #[serde(rename = "4:2:2")]
    Half,
    /// Colour at every second column and row, as H.264 streams and most JPEG
    /// cameras.
    #[serde(rename = "4:2:0")]
    Quarter,
}

/// What the camera's hardware and link do to the finished frame: a camera of lower
/// resolution than the stream, chroma subsampling, JPEG compression. The defaults
/// change nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Degradation {
    /// The camera's resolution over the stream's, (0, 1]: the frame is averaged
    /// down to it and scaled back up bilinearly (default 1: none).
    pub resolution_scale: f64,
    /// Colour sampling on the link: `4:4:4` (default), `4:2:2` or `4:2:0`.
    pub chroma_subsampling: Chroma,
    /// Each frame JPEG-compressed at this quality, 1-100, and decoded, as a camera
    /// that streams or records JPEG (default 0: not compressed).
    pub jpeg_quality: u8,
}

impl Default for Degradation {
    fn default() -> Degradation {
        Degradation {
            resolution_scale: 1.0,
            chroma_subsampling: Chroma::Full,
            jpeg_quality: 0,
        }
    }
}

/// The camera tilted off the mount the vehicle file gives (a knocked bracket, a
/// mount never surveyed, a vehicle trimmed nose-up), which nothing on board knows:
/// the camera's published transform keeps the nominal mount. The defaults change
/// nothing.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountError {
    /// Added to the mount's `pitch_down_deg`: positive looks further down, deg.
    pub pitch_deg: f64,
    /// Roll about the optical axis, positive turning the image clockwise, deg.
    pub roll_deg: f64,
}

/// Largest mount error, deg.
pub const MAX_MOUNT_ERROR_DEG: f64 = 30.0;

/// The whole look of a scenario (`appearance` in the scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Appearance {
    /// Seeds the sediment texture and the marine snow (default 0);
    /// [`Appearance::for_episode`] replaces it.
    pub seed: u64,
    pub water: WaterLook,
    pub backscatter: BackscatterLook,
    /// Per-channel gain on the final image (camera white balance under water's
    /// blue-green light) (default [0.90, 1.0, 0.96]; ones switch it off).
    pub color_cast_rgb: [f64; 3],
    /// Fraction of the light the lens loses at the image corners (natural
    /// vignetting, falling off as cos^4 of the angle off the axis), 0 to 0.9
    /// (default 0: none).
    pub vignetting: f64,
    pub light: LightLook,
    pub seabed: SeabedLook,
    pub marine_snow: MarineSnowLook,
    pub pipe: PipeLook,
    pub degradation: Degradation,
    pub mount_error: MountError,
    /// The lens's horizontal field of view over the vehicle file's, [0.1, 3] (a
    /// wider or narrower camera than the one configured; default 1). The camera's
    /// published calibration follows it.
    pub fov_scale: f64,
    /// Ranges of the per-episode domain randomisation (default: none).
    pub randomize: Randomize,
}

impl Default for Appearance {
    fn default() -> Appearance {
        Appearance {
            seed: 0,
            water: WaterLook::default(),
            backscatter: BackscatterLook::default(),
            color_cast_rgb: [0.90, 1.0, 0.96],
            vignetting: 0.0,
            light: LightLook::default(),
            seabed: SeabedLook::default(),
            marine_snow: MarineSnowLook::default(),
            pipe: PipeLook::default(),
            degradation: Degradation::default(),
            mount_error: MountError::default(),
            fov_scale: 1.0,
            randomize: Randomize::default(),
        }
    }
}

fn field(name: &str) -> String {
    format!("appearance.{name}")
}

fn check(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), CameraError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(CameraError::invalid(
            field(name),
            format!("must be in [{lo}, {hi}], got {v}"),
        ))
    }
}

fn check3(name: &str, v: &[f64; 3], lo: f64, hi: f64) -> Result<(), CameraError> {
    if v.iter().all(|x| x.is_finite() && (lo..=hi).contains(x)) {
        Ok(())
    } else {
        Err(CameraError::invalid(
            field(name),
            format!("each must be in [{lo}, {hi}], got {v:?}"),
        ))
    }
}

impl LightLook {
    /// Checks every value against its range; `at` is the key this light is under
    /// (`light`, or a lighting mode's).
    pub(super) fn validate(&self, at: &str) -> Result<(), CameraError> {
        let key = |n: &str| format!("{at}.{n}");
        check3(&key("ambient_rgb"), &self.ambient_rgb, 0.0, 100.0)?;
        check3(
            &key("surface_irradiance_rgb"),
            &self.surface_irradiance_rgb,
            0.0,
            100.0,
        )?;
        check3(
            &key("downwelling_attenuation_per_m"),
            &self.downwelling_attenuation_per_m,
            0.0,
            10.0,
        )?;
        check(&key("lamp_intensity"), self.lamp_intensity, 0.0, 1000.0)?;
        check(&key("lamp_beam_deg"), self.lamp_beam_deg, 1.0, 180.0)?;
        check(&key("pipe_occlusion"), self.pipe_occlusion, 0.0, 1.0)
    }
}

impl SeabedLook {
    /// Checks every value against its range; `at` is the key this look is under
    /// (`seabed`, or a seabed type's).
    pub(super) fn validate(&self, at: &str) -> Result<(), CameraError> {
        let key = |n: &str| format!("{at}.{n}");
        check3(&key("color_rgb"), &self.color_rgb, 0.0, 1.0)?;
        check(&key("texture_scale_m"), self.texture_scale_m, 0.01, 100.0)?;
        check(&key("texture_contrast"), self.texture_contrast, 0.0, 1.0)?;
        if !(1..=4).contains(&self.texture_octaves) {
            return Err(CameraError::invalid(
                field(&key("texture_octaves")),
                format!("must be in [1, 4], got {}", self.texture_octaves),
            ));
        }
        check(
            &key("ripple_wavelength_m"),
            self.ripple_wavelength_m,
            0.0,
            100.0,
        )?;
        check(&key("ripple_strength"), self.ripple_strength, 0.0, 10.0)?;
        check(
            &key("ripple_direction_deg"),
            self.ripple_direction_deg,
            -360.0,
            360.0,
        )
    }
}

impl PipeSurface {
    /// Checks every value against its range; `at` is the key this surface is under.
    pub(super) fn validate(&self, at: &str) -> Result<(), CameraError> {
        let key = |n: &str| format!("{at}.{n}");
        for (part, bands) in [("joints", &self.joints), ("anodes", &self.anodes)] {
            let spacing = key(&format!("{part}.spacing_m"));
            check(&spacing, bands.spacing_m, 0.0, 1000.0)?;
            check(&key(&format!("{part}.width_m")), bands.width_m, 0.0, 100.0)?;
            check3(
                &key(&format!("{part}.color_rgb")),
                &bands.color_rgb,
                0.0,
                1.0,
            )?;
        }
        let (w, g) = (&self.wrap, &self.growth);
        check(&key("wrap.pitch_m"), w.pitch_m, 0.0, 100.0)?;
        check(&key("wrap.width_m"), w.width_m, 0.0, 100.0)?;
        check3(&key("wrap.color_rgb"), &w.color_rgb, 0.0, 1.0)?;
        check(&key("growth.coverage"), g.coverage, 0.0, 1.0)?;
        check(&key("growth.patch_m"), g.patch_m, 0.01, 100.0)?;
        check3(&key("growth.color_rgb"), &g.color_rgb, 0.0, 1.0)
    }
}

impl Appearance {
    /// Parses and validates a scenario's `appearance` value; null gives the defaults.
    pub fn from_yaml(value: &serde_yaml_ng::Value) -> Result<Appearance, CameraError> {
        let appearance = if value.is_null() {
            Appearance::default()
        } else {
            serde_yaml_ng::from_value(value.clone()).map_err(|source| CameraError::Parse {
                section: "appearance",
                source,
            })?
        };
        appearance.validate()?;
        Ok(appearance)
    }

    /// [`Appearance::from_yaml`] of the mapping `ScenarioSpec::appearance`.
    pub fn from_mapping(mapping: &serde_yaml_ng::Mapping) -> Result<Appearance, CameraError> {
        Appearance::from_yaml(&serde_yaml_ng::Value::Mapping(mapping.clone()))
    }

    /// Sets one key of a scenario's `appearance` mapping from `KEY=VALUE`: the key
    /// dotted through its sections (`degradation.jpeg_quality`, sections made as
    /// needed), the value YAML (`30`, `[0.5, 1.0]`, `4:2:0`). How a command line
    /// flies a scenario under another look; the result is validated, so a misspelt
    /// key or a value out of range is refused by name.
    pub fn set_in_mapping(
        mapping: &mut serde_yaml_ng::Mapping,
        assignment: &str,
    ) -> Result<(), CameraError> {
        use serde_yaml_ng::Value;
        let Some((key, text)) = assignment.split_once('=') else {
            let why = "must be KEY=VALUE, e.g. degradation.jpeg_quality=30".to_owned();
            return Err(CameraError::invalid(field(assignment), why));
        };
        let keys: Vec<&str> = key.trim().split('.').collect();
        if keys.iter().any(|k| k.is_empty()) {
            let why = "needs a key, dotted through its sections".to_owned();
            return Err(CameraError::invalid(field(key), why));
        }
        let value: Value = serde_yaml_ng::from_str(text).map_err(|e| {
            CameraError::invalid(field(key), format!("{text:?} is not a YAML value: {e}"))
        })?;
        let (last, sections) = keys.split_last().expect("at least one key");
        let mut at = &mut *mapping;
        for (i, k) in sections.iter().enumerate() {
            let entry = at
                .entry(Value::from(*k))
                .or_insert_with(|| Value::Mapping(Default::default()));
            let Value::Mapping(next) = entry else {
                let why = "is a value, not a section".to_owned();
                return Err(CameraError::invalid(field(&keys[..=i].join(".")), why));
            };
            at = next;
        }
        at.insert(Value::from(*last), value);
        match Appearance::from_mapping(mapping) {
            Ok(_) => Ok(()),
            Err(CameraError::Parse { source, .. }) => Err(CameraError::invalid(
                field(key),
                format!("not taken: {source}"),
            )),
            Err(e) => Err(e),
        }
    }

    /// Everything that is not geometry switched off: uniform white light with no
    /// direction, no water, no texture, no snow, no cast. A pixel then shows exactly
    /// the albedo of what its centre ray meets (black for open water).
    pub fn clean() -> Appearance {
        Appearance {
            seed: 0,
            water: WaterLook {
                attenuation_per_m: [0.0; 3],
            },
            backscatter: BackscatterLook {
                strength: 0.0,
                ..BackscatterLook::default()
            },
            color_cast_rgb: [1.0; 3],
            vignetting: 0.0,
            light: LightLook {
                ambient_rgb: [1.0; 3],
                surface_irradiance_rgb: [0.0; 3],
                lamp_intensity: 0.0,
                pipe_occlusion: 0.0,
                ..LightLook::default()
            },
            seabed: SeabedLook {
                texture_contrast: 0.0,
                ..SeabedLook::default()
            },
            marine_snow: MarineSnowLook {
                density_per_m3: 0.0,
                ..MarineSnowLook::default()
            },
            pipe: PipeLook::default(),
            degradation: Degradation::default(),
            mount_error: MountError::default(),
            fov_scale: 1.0,
            randomize: Randomize::default(),
        }
    }

    /// Checks every value against its range; the error names the key.
    pub fn validate(&self) -> Result<(), CameraError> {
        check3(
            "water.attenuation_per_m",
            &self.water.attenuation_per_m,
            0.0,
            10.0,
        )?;
        check3(
            "backscatter.color_rgb",
            &self.backscatter.color_rgb,
            0.0,
            1.0,
        )?;
        check("backscatter.strength", self.backscatter.strength, 0.0, 10.0)?;
        check3("color_cast_rgb", &self.color_cast_rgb, 0.0, 10.0)?;
        check("vignetting", self.vignetting, 0.0, 0.9)?;
        self.light.validate("light")?;
        self.seabed.validate("seabed")?;
        let m = &self.marine_snow;
        check("marine_snow.density_per_m3", m.density_per_m3, 0.0, 1000.0)?;
        check("marine_snow.size_m", m.size_m, 1e-4, 0.1)?;
        check("marine_snow.brightness", m.brightness, 0.0, 10.0)?;
        check("marine_snow.max_range_m", m.max_range_m, 0.1, 20.0)?;
        check("pipe.diameter_scale", self.pipe.diameter_scale, 1e-3, 10.0)?;
        check3("pipe.color_gain_rgb", &self.pipe.color_gain_rgb, 0.0, 10.0)?;
        if let Some(rgb) = &self.pipe.color_rgb {
            check3("pipe.color_rgb", rgb, 0.0, 1.0)?;
        }
        self.pipe.surface.validate("pipe.surface")?;
        let d = &self.degradation;
        if !(d.resolution_scale.is_finite()
            && d.resolution_scale > 0.0
            && d.resolution_scale <= 1.0)
        {
            return Err(CameraError::invalid(
                field("degradation.resolution_scale"),
                format!("must be in (0, 1], got {}", d.resolution_scale),
            ));
        }
        if d.jpeg_quality > 100 {
            return Err(CameraError::invalid(
                field("degradation.jpeg_quality"),
                format!(
                    "must be 0 (none) or a quality in [1, 100], got {}",
                    d.jpeg_quality
                ),
            ));
        }
        let m = MAX_MOUNT_ERROR_DEG;
        check("mount_error.pitch_deg", self.mount_error.pitch_deg, -m, m)?;
        check("mount_error.roll_deg", self.mount_error.roll_deg, -m, m)?;
        check("fov_scale", self.fov_scale, 0.1, 3.0)?;
        self.randomize.validate()
    }

    /// The pipe as drawn: the scenario's pipe with this look's diameter and colour.
    pub fn pipe_spec(&self, pipe: &PipeSpec) -> PipeSpec {
        PipeSpec {
            points_m: pipe.points_m.clone(),
            diameter_m: pipe.diameter_m * self.pipe.diameter_scale,
            color_rgb: self.pipe_color_rgb(pipe),
            burial_fraction: pipe.burial_fraction,
        }
    }

    /// The drawn pipe colour, linear RGB [0, 1].
    pub fn pipe_color_rgb(&self, pipe: &PipeSpec) -> [f64; 3] {
        let base = self.pipe.color_rgb.unwrap_or(pipe.color_rgb);
        std::array::from_fn(|c| (base[c] * self.pipe.color_gain_rgb[c]).clamp(0.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Appearance, CameraError> {
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).expect("yaml");
        Appearance::from_yaml(&value)
    }

    #[test]
    fn defaults_partial_sections_and_clean_are_valid() {
        assert_eq!(parse("{}").expect("empty"), Appearance::default());
        let a =
            parse("water: {attenuation_per_m: [0.9, 0.5, 0.5]}\nmarine_snow: {density_per_m3: 0}")
                .expect("partial");
        assert_eq!(a.water.attenuation_per_m, [0.9, 0.5, 0.5]);
        assert_eq!(a.marine_snow.density_per_m3, 0.0);
        assert_eq!(a.marine_snow.size_m, MarineSnowLook::default().size_m);
        assert_eq!(a.light, LightLook::default());
        Appearance::clean().validate().expect("clean");
        let m = serde_yaml_ng::Mapping::new();
        assert_eq!(
            Appearance::from_mapping(&m).expect("mapping"),
            Appearance::default()
        );
    }

    #[test]
    fn a_key_set_from_the_command_line_reaches_the_look_or_is_refused_by_name() {
        let mut m: serde_yaml_ng::Mapping =
            serde_yaml_ng::from_str("vignetting: 0.3\ndegradation: {resolution_scale: 0.5}")
                .expect("yaml");
        for set in [
            "degradation.jpeg_quality=30",
            "degradation.chroma_subsampling=4:2:0",
            "mount_error.pitch_deg=-7.5",
            "randomize.mount_roll_deg=[-3, 3]",
        ] {
            Appearance::set_in_mapping(&mut m, set).expect(set);
        }
        let a = Appearance::from_mapping(&m).expect("valid");
        assert_eq!(a.vignetting, 0.3);
        assert_eq!(a.degradation.resolution_scale, 0.5);
        assert_eq!(a.degradation.jpeg_quality, 30);
        assert_eq!(a.degradation.chroma_subsampling, Chroma::Quarter);
        assert_eq!(a.mount_error.pitch_deg, -7.5);
        assert_eq!(a.randomize.mount_roll_deg, [-3.0, 3.0]);
        let refused = |set: &str| {
            let mut m = serde_yaml_ng::Mapping::new();
            Appearance::set_in_mapping(&mut m, set)
                .expect_err(set)
                .to_string()
        };
        let e = refused("degradation.jpeg_quality");
        assert!(e.contains("KEY=VALUE"), "{e}");
        let e = refused("mount_error.pitch_deg=45");
        assert!(
            e.starts_with("appearance.mount_error.pitch_deg: must be in"),
            "{e}"
        );
        let e = refused("mount_error.tilt_deg=4");
        assert!(e.contains("unknown field `tilt_deg`"), "{e}");
        let e = refused("vignetting.strength=0.3");
        assert!(
            e.starts_with("appearance.vignetting.strength: not taken:"),
            "{e}"
        );
        let mut m = serde_yaml_ng::Mapping::new();
        Appearance::set_in_mapping(&mut m, "vignetting=0.3").expect("a value");
        let e = Appearance::set_in_mapping(&mut m, "vignetting.strength=0.3")
            .expect_err("a value is not a section")
            .to_string();
        assert!(
            e.contains("appearance.vignetting: is a value, not a section"),
            "{e}"
        );
        let e = refused("..=1");
        assert!(e.contains("needs a key"), "{e}");
    }

    #[test]
    fn errors_name_the_key() {
        let field_of = |text: &str| match parse(text) {
            Err(CameraError::Invalid { field, .. }) => field,
            other => panic!("expected Invalid for {text}, got {other:?}"),
        };
        assert_eq!(
            field_of("water: {attenuation_per_m: [0.4, -0.1, 0.1]}"),
            "appearance.water.attenuation_per_m"
        );
        assert_eq!(
            field_of("seabed: {color_rgb: [1.5, 0, 0]}"),
            "appearance.seabed.color_rgb"
        );
        assert_eq!(
            field_of("seabed: {texture_octaves: 9}"),
            "appearance.seabed.texture_octaves"
        );
        assert_eq!(
            field_of("marine_snow: {max_range_m: 0}"),
            "appearance.marine_snow.max_range_m"
        );
        assert_eq!(
            field_of("pipe: {diameter_scale: 0}"),
            "appearance.pipe.diameter_scale"
        );
        assert_eq!(field_of("vignetting: 1.5"), "appearance.vignetting");
        assert_eq!(
            field_of("pipe: {surface: {joints: {spacing_m: -1}}}"),
            "appearance.pipe.surface.joints.spacing_m"
        );
        assert_eq!(
            field_of("seabed: {ripple_wavelength_m: .nan}"),
            "appearance.seabed.ripple_wavelength_m"
        );
        assert_eq!(
            field_of("randomize: {seabed_types: [{name: mud, seabed: {texture_octaves: 9}}]}"),
            "appearance.randomize.seabed_types[0].seabed.texture_octaves"
        );
        assert_eq!(
            field_of("randomize: {light_modes: [{name: night, weight: 0, light: {}}]}"),
            "appearance.randomize.light_modes[0] (night)"
        );
        assert_eq!(
            field_of(
                "randomize: {pipe_colors: [{name: grown, rgb: [0.4, 0.4, 0.4], surface: {growth: {coverage: 2}}}]}"
            ),
            "appearance.randomize.pipe_colors[0].surface.growth.coverage"
        );
        let e = parse("water: {turbidity: 3}").expect_err("unknown");
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    section: "appearance",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("turbidity"), "{e}");
    }

    #[test]
    fn drawn_pipe_follows_the_look() {
        let pipe = PipeSpec {
            points_m: vec![[0.0, 0.0], [1.0, 0.0]],
            diameter_m: 0.5,
            color_rgb: [0.8, 0.5, 0.1],
            burial_fraction: 0.25,
        };
        let mut a = Appearance::default();
        a.pipe.diameter_scale = 1.2;
        a.pipe.color_gain_rgb = [1.5, 1.0, 0.5];
        let drawn = a.pipe_spec(&pipe);
        assert!((drawn.diameter_m - 0.6).abs() < 1e-12);
        assert_eq!(drawn.color_rgb, [1.0, 0.5, 0.05]);
        assert_eq!(
            (drawn.points_m, drawn.burial_fraction),
            (pipe.points_m, 0.25)
        );
    }
}
