//! Marine snow: particles fixed in the world, found per frame in the cells around
//! the camera and drawn as soft blobs into the rows as they are shaded.

use super::mix64;
use super::water::{Lights, WaterLut};
use crate::camera::appearance::Appearance;
use crate::camera::projection::{CameraPose, Intrinsics};

/// Largest drawn marine snow particle, px.
const MAX_SNOW_RADIUS_PX: f64 = 4.0;

/// Marine snow fixed in the world: 1 m cells, each with a seeded handful of particles
/// (see [`crate::camera::MarineSnowLook`]), drawn as soft discs over the rendered radiance.
/// Particles hide nothing behind them and are hidden only by the seabed plane.
pub(in crate::camera) struct Snow {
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
pub(in crate::camera) struct Blob {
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
