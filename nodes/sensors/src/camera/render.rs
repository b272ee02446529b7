//! The renderer: everything that does not change between frames is built once (ray
//! tangents per column and row, ray lengths, lamp beam profile, sediment tile, water
//! and encoding tables). A frame is one pass over the rows: ray cast and shade a row
//! in f32, blend the marine snow that touches it, blur it horizontally, and emit the
//! row the vertical blur has completed, encoded to 8 bits. Working row by row keeps
//! the data in cache.

use super::CameraError;
use super::appearance::Appearance;
use super::config::CameraConfig;
use super::effects::{
    Blob, Degrade, Encoder, JPEG_MAX_PX, Lights, SeabedTable, Snow, WATER_ENTRIES, WaterLut,
    WyRand, blur_column_row, blur_row, fast_atan2, fast_max, fast_min, gaussian_kernel, round_bits,
};
use super::ground_truth::{GroundTruth, ground_truth};
use super::pipe_surface::SurfacePattern;
use super::projection::{CameraPose, Intrinsics};
use super::scene::{PipeShape, Segment, ShadowModel, prepare_segments};
use super::texture::SedimentTexture;
use auv_sim::world::PipelineField;
use nalgebra::{UnitQuaternion, Vector3};

/// Renders camera frames of a pipeline field for one camera and one appearance.
pub struct Renderer {
    config: CameraConfig,
    intrinsics: Intrinsics,
    appearance: Appearance,
    /// Optical-frame ray tangents x/z per column and y/z per row, at pixel centres.
    tan_x: Vec<f32>,
    tan_y: Vec<f32>,
    /// The lamp's Gaussian beam over |ray|^3, per pixel: with the ray's vertical
    /// component it gives the lamp on the seabed without a division.
    lamp_profile: Vec<f32>,
    texture: SedimentTexture,
    water: WaterLut,
    snow: Snow,
    kernel: Vec<f32>,
    encoder: Encoder,
    degrade: Degrade,
    // Per-frame scratch, kept to avoid allocating per frame.
    /// One shaded row, rgb.
    shaded: Vec<f32>,
    /// The last 2 radius + 1 horizontally blurred rows, rgb, row j in slot
    /// j mod (2 radius + 1): all the vertical pass needs.
    blurred: Vec<f32>,
    /// One fully blurred row, rgb.
    row: Vec<f32>,
    /// World ray of each column for the row y/z = 0.
    rays: Rays,
    scratch: RowScratch,
    blobs: Vec<Blob>,
    /// World direction of the optical y axis (rays move along it row by row).
    row_axis: [f32; 3],
    /// |ray| per pixel for the z = 1 optical rays, row-major.
    ray_norm: Vec<f32>,
    segments: Vec<Segment>,
    /// The contact shadow model and the (radius, axis height, strength) it is for.
    shadow: Option<([f64; 3], ShadowModel)>,
    /// The pipe's surface pattern and the radius it is for (None: a plain coating).
    pattern: Option<(f64, SurfacePattern)>,
    /// The lens's vignetting gain per pixel, row-major (empty: none).
    vignette: Vec<f32>,
    /// The water table with the seabed's colour and diffuse light folded in
    /// (`WaterLut::seabed_table`), for `seabed_key`.
    seabed_lut: Box<SeabedTable>,
    /// (albedo, diffuse light) the seabed table was built for.
    seabed_key: [f32; 6],
}

/// Validates `appearance`, and that a camera of `config`'s size can make the JPEG
/// frames it asks for.
fn validate_for_camera(config: &CameraConfig, appearance: &Appearance) -> Result<(), CameraError> {
    appearance.validate()?;
    let fov_deg = config.horizontal_fov_deg * appearance.fov_scale;
    if !(1.0..=170.0).contains(&fov_deg) {
        return Err(CameraError::invalid(
            "appearance.fov_scale",
            format!(
                "{} makes the camera's {} deg field of view {fov_deg} deg, outside [1, 170]",
                appearance.fov_scale, config.horizontal_fov_deg
            ),
        ));
    }
    let jpeg =
        appearance.degradation.jpeg_quality > 0 || appearance.randomize.jpeg_quality.is_some();
    if jpeg && config.width.max(config.height) > JPEG_MAX_PX {
        return Err(CameraError::invalid(
            "appearance.degradation.jpeg_quality",
            format!(
                "JPEG frames are at most {JPEG_MAX_PX} px a side; the camera is {}x{}",
                config.width, config.height
            ),
        ));
    }
    Ok(())
}

/// What the shading of one frame needs besides the ray.
struct Frame {
    altitude_m: f32,
    /// Camera position modulo the texture tile, m.
    tile_x_m: f32,
    tile_y_m: f32,
    inv_texel_m: f32,
    /// 1 / (altitude (fx texel)^2), for the texture level.
    mip_scale: f32,
    seabed_rgb: [f32; 3],
    seabed_light: [f32; 3],
    pipe_rgb: [f32; 3],
    lights: Lights,
}

impl Renderer {
    /// A renderer for `config` showing `appearance` (both validated here).
    pub fn new(config: &CameraConfig, appearance: &Appearance) -> Result<Renderer, CameraError> {
        config.validate()?;
        validate_for_camera(config, appearance)?;
        let w = config.width as usize;
        let kernel = gaussian_kernel(config.blur_sigma_px);
        let kernel_len = kernel.len();
        let mut renderer = Renderer {
            config: config.clone(),
            intrinsics: config.intrinsics(),
            appearance: appearance.clone(),
            tan_x: Vec::new(),
            tan_y: Vec::new(),
            lamp_profile: Vec::new(),
            texture: SedimentTexture::new(&appearance.seabed, appearance.seed),
            water: WaterLut::new(appearance),
            snow: Snow::new(appearance),
            kernel,
            encoder: Encoder::new(appearance.color_cast_rgb, config.gamma, config.noise_std_dn),
            degrade: Degrade::new(&appearance.degradation, config.width, config.height),
            shaded: vec![0.0; 3 * w],
            blurred: vec![0.0; 3 * w * (2 * (kernel_len / 2) + 1)],
            row: vec![0.0; 3 * w],
            rays: Rays {
                x: vec![0.0; w],
                y: vec![0.0; w],
                z: vec![0.0; w],
            },
            scratch: RowScratch::new(w),
            blobs: Vec::new(),
            row_axis: [0.0; 3],
            ray_norm: Vec::new(),
            segments: Vec::new(),
            shadow: None,
            pattern: None,
            vignette: Vec::new(),
            seabed_lut: Box::new([[0.0; 9]; WATER_ENTRIES]),
            seabed_key: [f32::NAN; 6],
        };
        renderer.build_lens();
        Ok(renderer)
    }

    /// The intrinsics of the appearance's lens and every table built on them: the
    /// ray tangents, their norms, the lamp's beam and the vignetting.
    fn build_lens(&mut self) {
        let (config, fov_scale) = (&self.config, self.appearance.fov_scale);
        let k = Intrinsics::from_fov(
            config.width,
            config.height,
            config.horizontal_fov_deg * fov_scale,
        );
        let (w, h) = (config.width as usize, config.height as usize);
        self.tan_x = (0..w)
            .map(|i| ((i as f64 + 0.5 - k.cx_px) / k.fx_px) as f32)
            .collect();
        self.tan_y = (0..h)
            .map(|j| ((j as f64 + 0.5 - k.cy_px) / k.fy_px) as f32)
            .collect();
        let (tan_x, tan_y) = (&self.tan_x, &self.tan_y);
        self.ray_norm = tan_y
            .iter()
            .flat_map(|b| tan_x.iter().map(move |a| (1.0 + a * a + b * b).sqrt()))
            .collect();
        self.intrinsics = k;
        self.build_beam();
        self.build_vignette();
    }

    /// The vignetting gain per pixel: 1 - v (1 - cos^4) / (1 - cos^4 at the corner),
    /// so the corners lose the fraction v of their light; empty when v is 0.
    fn build_vignette(&mut self) {
        let v = self.appearance.vignetting as f32;
        self.vignette.clear();
        if v <= 0.0 {
            return;
        }
        let cos4 = |n: f32| 1.0 / (n * n * n * n);
        let corner = self.ray_norm.iter().copied().fold(1.0f32, f32::max);
        let span = (1.0 - cos4(corner)).max(1e-6);
        self.vignette = self
            .ray_norm
            .iter()
            .map(|&n| 1.0 - v * (1.0 - cos4(n)) / span)
            .collect();
    }

    fn build_beam(&mut self) {
        let s = self
            .appearance
            .light
            .lamp_beam_deg
            .min(89.0)
            .to_radians()
            .tan() as f32;
        let g = |t: f32| (-(t * t) / (2.0 * s * s)).exp();
        let w = self.tan_x.len();
        self.lamp_profile = self
            .ray_norm
            .iter()
            .enumerate()
            .map(|(k, &n)| {
                let (a, b) = (self.tan_x[k % w], self.tan_y[k / w]);
                g(a) * g(b) / (n * n * n)
            })
            .collect();
    }

    /// Switches to another appearance (a new episode): rebuilds the texture and the
    /// tables (about 6 ms, mostly the sediment tile).
    pub fn set_appearance(&mut self, appearance: &Appearance) -> Result<(), CameraError> {
        validate_for_camera(&self.config, appearance)?;
        self.appearance = appearance.clone();
        self.texture = SedimentTexture::new(&appearance.seabed, appearance.seed);
        self.water = WaterLut::new(appearance);
        self.seabed_key = [f32::NAN; 6];
        self.snow = Snow::new(appearance);
        self.encoder = Encoder::new(
            appearance.color_cast_rgb,
            self.config.gamma,
            self.config.noise_std_dn,
        );
        self.degrade = Degrade::new(
            &appearance.degradation,
            self.config.width,
            self.config.height,
        );
        self.build_lens();
        self.pattern = None;
        Ok(())
    }

    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    pub fn appearance(&self) -> &Appearance {
        &self.appearance
    }

    pub fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }

    /// The optical frame for a vehicle pose, with this appearance's mount error.
    pub fn pose(&self, position_enu: Vector3<f64>, attitude: UnitQuaternion<f64>) -> CameraPose {
        CameraPose::new(
            &self.config,
            &self.appearance.mount_error,
            position_enu,
            attitude,
        )
    }

    /// The pipe's centre line in the image for a vehicle pose, without rendering.
    pub fn ground_truth(
        &self,
        field: &PipelineField,
        position_enu: Vector3<f64>,
        attitude: UnitQuaternion<f64>,
    ) -> GroundTruth {
        let pipe = PipeShape::new(&field.pipe, self.appearance.pipe.diameter_scale);
        ground_truth(
            &self.pose(position_enu, attitude),
            &self.intrinsics,
            &pipe,
            -field.seabed_depth_m,
            f64::from(self.water.far_m),
        )
    }

    /// Renders the frame seen from a vehicle at `position_enu` (world ENU, m) with
    /// `attitude` (body FLU -> world ENU) into `out` (rgb8, row-major, resized to
    /// width * height * 3), and returns the pipe's centre line in it. `frame_seed`
    /// seeds the sensor noise only: the same pose and seed give the same bytes.
    pub fn render(
        &mut self,
        field: &PipelineField,
        position_enu: Vector3<f64>,
        attitude: UnitQuaternion<f64>,
        frame_seed: u64,
        out: &mut Vec<u8>,
    ) -> GroundTruth {
        let pose = self.pose(position_enu, attitude);
        let seabed_z = -field.seabed_depth_m;
        let pipe = PipeShape::new(&field.pipe, self.appearance.pipe.diameter_scale);
        let far_m = f64::from(self.water.far_m);
        let truth = ground_truth(&pose, &self.intrinsics, &pipe, seabed_z, far_m);
        let altitude = pose.origin_enu.z - seabed_z;
        let (w, h) = (self.config.width as usize, self.config.height as usize);
        let row_len = 3 * w;
        out.resize(row_len * h, 0);
        let mut rng = WyRand::new(frame_seed ^ 0x006e_6f69_7365);
        let radius = self.kernel.len() / 2;
        // Inside the seabed there is no light: every row stays black.
        let inside = altitude <= 0.0;
        let frame = self.frame(field, &pose, altitude.max(1e-3));
        if !inside {
            let shadow = self.shadow_model(&pipe);
            self.update_pattern(pipe.radius_m);
            prepare_segments(
                &mut self.segments,
                &pipe,
                seabed_z,
                &pose,
                &self.intrinsics,
                far_m,
                shadow,
            );
            let key = [
                frame.seabed_rgb[0],
                frame.seabed_rgb[1],
                frame.seabed_rgb[2],
                frame.seabed_light[0],
                frame.seabed_light[1],
                frame.seabed_light[2],
            ];
            if key != self.seabed_key {
                self.seabed_lut = self
                    .water
                    .seabed_table(frame.seabed_rgb, frame.seabed_light);
                self.seabed_key = key;
            }
            self.snow.blobs(
                &mut self.blobs,
                &self.intrinsics,
                &pose,
                seabed_z,
                &frame.lights,
                &self.water,
            );
            self.prepare_rays(&pose);
        }
        let mut snow_start = 0;
        for j in 0..h {
            if inside {
                self.shaded.fill(0.0);
            } else if frame.lights.lamp > 0.0 {
                self.shade_row::<true>(j, &frame);
            } else {
                self.shade_row::<false>(j, &frame);
            }
            if !inside {
                Blob::apply_row(&self.blobs, &mut snow_start, j, &mut self.shaded);
                if let Some(gains) = self.vignette.get(j * w..(j + 1) * w) {
                    for (px, &g) in self.shaded.chunks_exact_mut(3).zip(gains) {
                        px.iter_mut().for_each(|c| *c *= g);
                    }
                }
            }
            if self.kernel.is_empty() {
                let dst = &mut out[j * row_len..(j + 1) * row_len];
                self.encoder.encode_row(&self.shaded, dst, &mut rng);
                continue;
            }
            let slot = j % (2 * radius + 1);
            let dst = &mut self.blurred[slot * row_len..(slot + 1) * row_len];
            blur_row(&self.shaded, dst, w, &self.kernel);
            if j >= radius {
                self.emit_blurred(j - radius, out, &mut rng);
            }
        }
        if !self.kernel.is_empty() {
            for y in h.saturating_sub(radius)..h {
                self.emit_blurred(y, out, &mut rng);
            }
        }
        let (width, height) = (self.config.width, self.config.height);
        self.degrade.apply(out, width, height);
        truth
    }

    /// The contact shadow for the drawn pipe (None when occlusion is off), rebuilt
    /// only when the pipe's size or the strength changes.
    fn shadow_model(&mut self, pipe: &PipeShape) -> Option<ShadowModel> {
        let strength = self.appearance.light.pipe_occlusion;
        if strength <= 0.0 {
            return None;
        }
        let key = [pipe.radius_m, pipe.axis_height_m(), strength];
        match self.shadow {
            Some((k, model)) if k == key => Some(model),
            _ => {
                let model = ShadowModel::new(key[0], key[1], key[2]);
                self.shadow = Some((key, model));
                Some(model)
            }
        }
    }

    /// The surface pattern for a pipe of `radius_m`, rebuilt when the radius changes.
    fn update_pattern(&mut self, radius_m: f64) {
        let surface = &self.appearance.pipe.surface;
        if surface.is_plain() || self.pattern.as_ref().is_some_and(|(r, _)| *r == radius_m) {
            return;
        }
        self.pattern =
            SurfacePattern::new(surface, radius_m, self.appearance.seed).map(|p| (radius_m, p));
    }

    /// Vertical blur and encoding of output row `y` (the rows it needs are blurred
    /// horizontally already).
    fn emit_blurred(&mut self, y: usize, out: &mut [u8], rng: &mut WyRand) {
        let h = self.config.height as usize;
        let row_len = self.row.len();
        let slots = self.kernel.len() / 2 * 2 + 1;
        blur_column_row(&self.blurred, &mut self.row, y, h, slots, &self.kernel);
        if let Some(dst) = out.get_mut(y * row_len..(y + 1) * row_len) {
            self.encoder.encode_row(&self.row, dst, rng);
        }
    }

    /// The world ray of each column for the row through the principal point.
    fn prepare_rays(&mut self, pose: &CameraPose) {
        let m = pose.world_from_optical.matrix();
        let col = |c: usize| [m[(0, c)] as f32, m[(1, c)] as f32, m[(2, c)] as f32];
        let (r0, r2) = (col(0), col(2));
        let rays = &mut self.rays;
        for (i, &a) in self.tan_x.iter().enumerate() {
            rays.x[i] = a * r0[0] + r2[0];
            rays.y[i] = a * r0[1] + r2[1];
            rays.z[i] = a * r0[2] + r2[2];
        }
        self.row_axis = col(1);
    }

    fn frame(&self, field: &PipelineField, pose: &CameraPose, altitude: f64) -> Frame {
        let a = &self.appearance;
        let lights = Lights::new(a, field.seabed_depth_m);
        let t = &self.texture;
        let o = pose.origin_enu;
        Frame {
            altitude_m: altitude as f32,
            tile_x_m: o.x.rem_euclid(t.tile_m) as f32,
            tile_y_m: o.y.rem_euclid(t.tile_m) as f32,
            inv_texel_m: (1.0 / t.texel_m) as f32,
            mip_scale: (1.0 / (altitude * (self.intrinsics.fx_px * t.texel_m).powi(2))) as f32,
            seabed_rgb: a.seabed.color_rgb.map(|v| v as f32),
            seabed_light: std::array::from_fn(|c| lights.ambient[c] + lights.downwelling[c]),
            pipe_rgb: a.pipe_color_rgb(&field.pipe).map(|v| v as f32),
            lights,
        }
    }

    /// Ray casts and shades row `j` into `self.shaded`, in passes: the seabed ray
    /// parameter for every pixel, the pipe cylinders over their spans, the table
    /// indices for every pixel (these three vectorise), then the table lookups and
    /// the shading.
    // Out of line: called once per row, and profiles then show the shading apart.
    #[inline(never)]
    fn shade_row<const LAMP: bool>(&mut self, j: usize, f: &Frame) {
        let w = self.tan_x.len();
        let b = self.tan_y.get(j).copied().unwrap_or(0.0);
        let r1 = self.row_axis;
        let (ox, oy, oz) = (b * r1[0], b * r1[1], b * r1[2]);
        let norm = self.ray_norm.get(j * w..(j + 1) * w).unwrap_or(&[]);
        let profile = self.lamp_profile.get(j * w..(j + 1) * w).unwrap_or(&[]);
        let rays = &self.rays;
        let s = &mut self.scratch;
        let h = f.altitude_m;

        // The seabed: z = -h relative to the camera.
        for (t, &rz) in s.t.iter_mut().zip(&rays.z) {
            let dz = rz + oz;
            *t = if dz < -1e-7 { h / -dz } else { f32::INFINITY };
        }

        // The pipe over each cylinder's span of this row, and its shadow on the
        // seabed over the wider span around it.
        s.pipe.fill(false);
        s.light.fill(1.0);
        for seg in &self.segments {
            let (p0, p1) = seg.pipe.span(j);
            let (s0, s1) = seg.shadow.map_or((0, 0), |b| b.span(j));
            for i in p0..p1.min(w) {
                let (dx, dy, dz) = (rays.x[i] + ox, rays.y[i] + oy, rays.z[i] + oz);
                if let Some(hit) = seg.hit(dx, dy, dz, s.t[i]) {
                    s.t[i] = hit.t;
                    s.pipe[i] = true;
                    s.pipe_up[i] = hit.normal_z.max(0.0);
                    s.pipe_facing[i] = (-hit.normal_dot_ray).max(0.0);
                    if let Some((_, pattern)) = &self.pattern {
                        s.pipe_along[i] = hit.along_m;
                        if pattern.needs_round() {
                            s.pipe_round[i] =
                                fast_atan2(hit.normal_n, hit.normal_z) / std::f32::consts::TAU;
                        }
                    }
                }
            }
            if seg.shadow.is_none() {
                continue;
            }
            let (s0, s1) = (s0.min(w), s1.min(w));
            let range = s0..s1.max(s0);
            let (xs, ys) = (&rays.x[range.clone()], &rays.y[range.clone()]);
            let ts = &s.t[range.clone()];
            let lights = &mut s.light[range];
            for (((light, &t), &rx), &ry) in lights.iter_mut().zip(ts).zip(xs).zip(ys) {
                *light = fast_min(*light, seg.light_kept(rx + ox, ry + oy, t));
            }
        }

        // Path length, water table index, texture index, lamp.
        let water = &self.water;
        let (far, per_m) = (water.far_m, water.entries_per_m());
        let pixels = s.t.iter().zip(norm).zip(rays.x.iter().zip(&rays.y));
        let outputs = s
            .dist
            .iter_mut()
            .zip(s.water_index.iter_mut())
            .zip(s.texel_index.iter_mut());
        for (((&t, &n), (&rx, &ry)), ((dist, wi), ti)) in pixels.zip(outputs) {
            let d = t * n;
            *dist = d;
            *wi = round_bits(fast_min(d, far) * per_m) & (WATER_ENTRIES as u32 - 1);
            let x = (f.tile_x_m + t * (rx + ox)) * f.inv_texel_m;
            let y = (f.tile_y_m + t * (ry + oy)) * f.inv_texel_m;
            // (footprint / texel)^2 = dist^3 / (h (fx texel)^2).
            *ti = SedimentTexture::index(x, y, d * d * d * f.mip_scale);
        }
        if LAMP {
            // The lamp beside the camera on the seabed: beam / d^2 times
            // cos(incidence) = h / d, and d = h |ray| / -dz.
            let k = f.lights.lamp / (h * h);
            for ((lamp, &p), &rz) in s.lamp.iter_mut().zip(profile).zip(&rays.z) {
                let down = fast_max(-(rz + oz), 0.0);
                *lamp = k * p * down * down * down;
            }
        }

        // Lookups and shading.
        let lights = &f.lights;
        let pattern = self.pattern.as_ref().map(|(_, p)| p);
        let seabed_lut = &self.seabed_lut;
        let texture = &self.texture;
        let veil = water.veil;
        let per_pixel = s
            .dist
            .iter()
            .zip(&s.water_index)
            .zip(&s.texel_index)
            .zip(&s.light);
        let shaded = self.shaded.chunks_exact_mut(3).zip(per_pixel).zip(&s.lamp);
        for (i, ((px, (((&d, &wi), &ti), &kept)), &lamp)) in shaded.enumerate() {
            if d >= far {
                px.copy_from_slice(&veil);
                continue;
            }
            if s.pipe.get(i).copied().unwrap_or(false) {
                let e = water.entry(wi);
                let up = s.pipe_up.get(i).copied().unwrap_or(0.0);
                let lamp = if LAMP {
                    // beam / d^2 times the pipe's own cosine, facing / |ray|.
                    let n = norm.get(i).copied().unwrap_or(1.0);
                    let p = profile.get(i).copied().unwrap_or(0.0);
                    let facing = s.pipe_facing.get(i).copied().unwrap_or(0.0);
                    f.lights.lamp * p * n * n * facing / (d * d)
                } else {
                    0.0
                };
                let albedo = match pattern {
                    Some(p) => p.albedo(
                        f.pipe_rgb,
                        s.pipe_along.get(i).copied().unwrap_or(0.0),
                        s.pipe_round.get(i).copied().unwrap_or(0.0),
                    ),
                    None => f.pipe_rgb,
                };
                for c in 0..3 {
                    let light = lights.ambient[c] + lights.downwelling[c] * up + lamp * e[c];
                    px[c] = albedo[c] * light * e[c] + e[3 + c];
                }
            } else {
                let tex = texture.texel(ti);
                let k = &seabed_lut[wi as usize & (WATER_ENTRIES - 1)];
                if LAMP {
                    // The lamp is beside the camera: the pipe's shadow of it is
                    // hidden behind the pipe, so only the diffuse light is occluded.
                    for c in 0..3 {
                        px[c] = tex * (k[c] * kept + k[6 + c] * lamp) + k[3 + c];
                    }
                } else {
                    let tex = tex * kept;
                    for c in 0..3 {
                        px[c] = k[c] * tex + k[3 + c];
                    }
                }
            }
        }
    }
}

/// World rays of the row through the principal point, per column, split by axis so
/// the per-row passes vectorise.
#[derive(Default)]
struct Rays {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

/// Per-pixel working values of one row.
#[derive(Default)]
struct RowScratch {
    /// Ray parameter of the nearest hit (the ray is not normalised).
    t: Vec<f32>,
    /// Path length, m.
    dist: Vec<f32>,
    water_index: Vec<u32>,
    texel_index: Vec<u32>,
    /// Lamp irradiance factor (beam / d^2).
    lamp: Vec<f32>,
    pipe: Vec<bool>,
    /// Fraction of the diffuse light reaching the seabed (the pipe's shadow).
    light: Vec<f32>,
    /// Pipe surface: upward normal component, and -normal . ray.
    pipe_up: Vec<f32>,
    pipe_facing: Vec<f32>,
    /// Pipe surface coordinates for its pattern: along the centre line, m, and round
    /// the circumference from the top, turns.
    pipe_along: Vec<f32>,
    pipe_round: Vec<f32>,
}

impl RowScratch {
    fn new(width: usize) -> RowScratch {
        RowScratch {
            t: vec![0.0; width],
            dist: vec![0.0; width],
            water_index: vec![0; width],
            texel_index: vec![0; width],
            lamp: vec![0.0; width],
            pipe: vec![false; width],
            light: vec![1.0; width],
            pipe_up: vec![0.0; width],
            pipe_facing: vec![0.0; width],
            pipe_along: vec![0.0; width],
            pipe_round: vec![0.0; width],
        }
    }
}
