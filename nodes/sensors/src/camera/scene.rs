//! The scene's geometry for one frame: the seabed plane and the pipe as one cylinder
//! per polyline segment, lying on the seabed with its axis at
//! `radius * (1 - 2 * burial_fraction)` above it (the seabed plane hides the buried
//! part). Segments are culled against the view and given a pixel band (their box,
//! narrowed per row to between their silhouette lines), so a pixel tests only the
//! cylinders that can cover it. The pipe also hides part of the diffuse light from
//! the seabed beside it: a soft contact shadow, in closed form per pixel.

use super::effects::{fast_max, fast_min};
use super::projection::{CameraPose, Intrinsics};
use auv_sim::scenario::PipeSpec;
use nalgebra::Vector3;

/// Closest distance along the optical axis at which geometry is drawn, m.
pub(super) const NEAR_M: f64 = 0.05;

/// The drawn pipe: the scenario's centre line with the appearance's radius.
#[derive(Debug, Clone, Copy)]
pub(super) struct PipeShape<'a> {
    pub points_m: &'a [[f64; 2]],
    pub radius_m: f64,
    pub burial_fraction: f64,
}

impl PipeShape<'_> {
    /// Height of the axis above the seabed, m.
    pub fn axis_height_m(&self) -> f64 {
        self.radius_m * (1.0 - 2.0 * self.burial_fraction)
    }
}

impl<'a> PipeShape<'a> {
    pub fn new(pipe: &'a PipeSpec, diameter_scale: f64) -> PipeShape<'a> {
        PipeShape {
            points_m: &pipe.points_m,
            radius_m: 0.5 * pipe.diameter_m * diameter_scale,
            burial_fraction: pipe.burial_fraction,
        }
    }
}

/// A ray's hit on a pipe cylinder.
#[derive(Debug, Clone, Copy)]
pub(super) struct PipeHit {
    /// Ray parameter (the ray direction is not normalised).
    pub t: f32,
    /// Surface normal dotted with the ray direction, and its vertical component.
    pub normal_dot_ray: f32,
    pub normal_z: f32,
    /// The normal's horizontal component across the axis (to the left of it).
    pub normal_n: f32,
    /// Where along the pipe's centre line, from its first point, m.
    pub along_m: f32,
}

/// Diffuse light on the seabed is occluded by the pipe out to this many radii from
/// its axis.
const SHADOW_REACH_RADII: f64 = 4.0;

/// Where a cylinder (or a wider one around the same axis) can appear in the image:
/// a pixel box, narrowed per row to the band between the two planes through the
/// camera centre that touch the cylinder.
#[derive(Debug, Clone, Copy)]
pub(super) struct Band {
    /// Pixel box [x0, x1) x [y0, y1).
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
    /// The touching planes as image half-planes a x + b y + c >= 0 (corner-origin px)
    /// that contain the cylinder; None when the camera is inside it.
    planes: Option<[[f32; 3]; 2]>,
}

impl Band {
    /// The pixel columns [lo, hi) of row `j` that may show the cylinder (with a pixel
    /// of margin); empty outside the box.
    #[inline]
    pub fn span(&self, j: usize) -> (usize, usize) {
        if !(self.y0 <= j && j < self.y1) {
            return (0, 0);
        }
        let y = j as f32 + 0.5;
        let (mut lo, mut hi) = (self.x0 as f32, self.x1 as f32);
        for [a, b, c] in self.planes.unwrap_or_default() {
            let rest = b * y + c;
            if a.abs() < 1e-9 {
                if rest < 0.0 {
                    return (0, 0);
                }
            } else if a > 0.0 {
                // Pixel i (centre i + 0.5) is kept while i + 0.5 >= -rest / a - 1.
                lo = lo.max((-rest / a - 1.5).ceil());
            } else {
                hi = hi.min((-rest / a + 0.5).floor() + 1.0);
            }
        }
        if hi <= lo {
            return (0, 0);
        }
        (lo as usize, (hi as usize).min(self.x1))
    }
}

/// One cylinder prepared for a frame, in coordinates relative to the camera centre.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    /// Where the pipe itself can appear.
    pub pipe: Band,
    /// Where its shadow on the seabed can appear (None: occlusion off).
    pub shadow: Option<Band>,
    /// Horizontal unit axis and the horizontal normal to it.
    ux: f32,
    uy: f32,
    nx: f32,
    ny: f32,
    /// Camera centre relative to the segment start on the axis, in (u, n, z).
    wu: f32,
    wn: f32,
    wz: f32,
    /// wn^2 + wz^2 - r^2 (> 0: the camera is outside).
    c: f32,
    /// Extent along the axis (joints are extended to close the bend).
    s_min: f32,
    s_max: f32,
    /// Length of the centre line before this segment's start, m.
    s_start: f32,
    axis_height: f32,
    inv_r: f32,
    /// The shadow's model (see [`ShadowModel`]).
    shadow_model: ShadowModel,
}

/// The fraction of a uniform (cosine-weighted) sky that a long cylinder of radius `r`
/// hides from a point on the ground `delta` to the side of its axis, the axis being
/// `a` above the ground: in the plane across the axis the cylinder is a disc seen
/// at angle phi from the zenith with angular radius alpha, hiding
/// (sin(min(phi + alpha, 90 deg)) - sin(phi - alpha)) / 2.
#[inline(always)]
fn sky_blocked(delta: f32, a: f32, r: f32) -> f32 {
    let d2 = delta * delta + a * a;
    if d2 <= r * r {
        return 1.0;
    }
    let inv_d = 1.0 / d2.sqrt();
    let (sd, cd, sa) = (delta.abs() * inv_d, a * inv_d, r * inv_d);
    let ca = (1.0 - sa * sa).max(0.0).sqrt();
    if cd * ca + sd * sa <= 0.0 {
        // The whole disc is below the horizon.
        return 0.0;
    }
    let lo = sd * ca - cd * sa;
    let hi = if cd * ca - sd * sa < 0.0 {
        1.0
    } else {
        sd * ca + cd * sa
    };
    (0.5 * (hi - lo)).clamp(0.0, 1.0)
}

impl Segment {
    /// The nearer intersection of the ray `d` from the camera centre with this
    /// cylinder, if it is above the seabed, within the segment and before `t_max`.
    #[inline(always)]
    pub fn hit(&self, dx: f32, dy: f32, dz: f32, t_max: f32) -> Option<PipeHit> {
        let dn = dx * self.nx + dy * self.ny;
        let a = dn * dn + dz * dz;
        let bh = self.wn * dn + self.wz * dz;
        let disc = bh * bh - a * self.c;
        if disc < 0.0 || bh >= 0.0 {
            return None;
        }
        let t = (-bh - disc.sqrt()) / a;
        if t >= t_max {
            return None;
        }
        let s = self.wu + t * (dx * self.ux + dy * self.uy);
        let hz = self.wz + t * dz;
        if s < self.s_min || s > self.s_max || hz < -self.axis_height {
            return None;
        }
        let (nn, nz) = ((self.wn + t * dn) * self.inv_r, hz * self.inv_r);
        Some(PipeHit {
            t,
            normal_dot_ray: nn * dn + nz * dz,
            normal_z: nz,
            normal_n: nn,
            along_m: self.s_start + s,
        })
    }

    /// The fraction of the diffuse light kept at the seabed point `t` along the ray
    /// `d` (1 past the segment's ends). Branch-free, so a span of these vectorises.
    #[inline(always)]
    pub fn light_kept(&self, dx: f32, dy: f32, t: f32) -> f32 {
        let s = self.wu + t * (dx * self.ux + dy * self.uy);
        let delta = self.wn + t * (dx * self.nx + dy * self.ny);
        let kept = self.shadow_model.kept(delta);
        if s < self.s_min || s > self.s_max {
            1.0
        } else {
            kept
        }
    }
}

/// The pipe's contact shadow as a function of the lateral offset delta of a seabed
/// point from the axis: the hidden sky fraction ([`sky_blocked`]) is modelled as
/// `min(1, A / (delta^2 + B))`, fitted over the reach (4 radii) beyond where the
/// seabed meets the pipe; for a pipe resting on the seabed this is the exact
/// r^2 / (delta^2 + r^2), buried ones are within 0.03. The fraction at the
/// reach is taken off so the shadow fades to nothing there. Build it once per pipe
/// (a few hundred evaluations of the exact fraction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ShadowModel {
    a: f32,
    b: f32,
    edge: f32,
    /// strength / (1 - edge).
    gain: f32,
}

impl ShadowModel {
    pub fn new(radius_m: f64, axis_height_m: f64, strength: f64) -> ShadowModel {
        let (r, h) = (radius_m as f32, axis_height_m as f32);
        let reach = SHADOW_REACH_RADII as f32 * r;
        // Where the seabed meets the pipe (under the axis if it rests on it).
        let contact = (r * r - h * h).max(0.0).sqrt();
        let samples: Vec<(f32, f32)> = (0..48)
            .map(|k| {
                let delta = contact + 0.01 * r + (reach - contact - 0.01 * r) * k as f32 / 47.0;
                (delta, sky_blocked(delta, h, r))
            })
            .collect();
        let far_field = 0.25 * (h + r) * (h + r);
        // Exact at a point just beside the contact, A from 0.3 to 1 of the far-field
        // value (a + r)^2 / 4; keep the fit with the smallest worst error.
        let mut best = (f32::INFINITY, far_field, r * r);
        for beside in [0.01, 0.03, 0.1] {
            let x = contact + beside * r;
            let y = sky_blocked(x, h, r).max(1e-3);
            for k in 0..=32 {
                let a = far_field * (0.3 + 0.7 * k as f32 / 32.0);
                // delta^2 + B stays positive beyond the contact.
                let b = (a / y - x * x).max(-0.999 * contact * contact + 1e-9);
                let worst = samples
                    .iter()
                    .map(|&(d, exact)| (exact - (a / (d * d + b)).min(1.0)).abs())
                    .fold(0.0f32, f32::max);
                if worst < best.0 {
                    best = (worst, a, b);
                }
            }
        }
        let (_, a, b) = best;
        let edge = (a / (reach * reach + b)).min(0.999);
        ShadowModel {
            a,
            b,
            edge,
            gain: strength as f32 / (1.0 - edge),
        }
    }

    /// The hidden sky fraction at lateral offset `delta`, m.
    #[inline(always)]
    pub fn blocked(&self, delta: f32) -> f32 {
        fast_min(self.a / (delta * delta + self.b), 1.0)
    }

    /// The fraction of the diffuse light kept at lateral offset `delta`, m.
    #[inline(always)]
    pub fn kept(&self, delta: f32) -> f32 {
        1.0 - self.gain * fast_max(self.blocked(delta) - self.edge, 0.0)
    }
}

/// How far each segment is extended at its start and end so consecutive cylinders
/// meet on the outside of a bend: r tan(turn / 2), at most 2 r.
fn joint_extensions(points: &[[f64; 2]], r: f64) -> Vec<(f64, f64)> {
    let dirs: Vec<Vector3<f64>> = points
        .windows(2)
        .map(|w| Vector3::new(w[1][0] - w[0][0], w[1][1] - w[0][1], 0.0).normalize())
        .collect();
    let ext = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let turn = a.dot(b).clamp(-1.0, 1.0).acos();
        (r * (0.5 * turn).tan()).min(2.0 * r)
    };
    (0..dirs.len())
        .map(|k| {
            let start = if k > 0 {
                ext(&dirs[k - 1], &dirs[k])
            } else {
                0.0
            };
            let end = dirs.get(k + 1).map_or(0.0, |next| ext(&dirs[k], next));
            (start, end)
        })
        .collect()
}

/// Clips the optical-frame segment a-b to z in [z_lo, z_hi]; None when nothing is left.
pub(super) fn clip_depth(
    a: Vector3<f64>,
    b: Vector3<f64>,
    z_lo: f64,
    z_hi: f64,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let (mut l0, mut l1) = (0.0f64, 1.0f64);
    let dz = b.z - a.z;
    for (bound, sign) in [(z_lo, 1.0), (z_hi, -1.0)] {
        // Keep sign * (z - bound) >= 0.
        let f0 = sign * (a.z - bound);
        let fd = sign * dz;
        if fd.abs() < 1e-12 {
            if f0 < 0.0 {
                return None;
            }
        } else {
            let l = -f0 / fd;
            if fd > 0.0 {
                l0 = l0.max(l);
            } else {
                l1 = l1.min(l);
            }
        }
    }
    (l0 < l1).then(|| (a + (b - a) * l0, a + (b - a) * l1))
}

/// The pixel band of the cylinder of `radius` around the optical-frame axis a-b
/// (clipped to the drawn depth range), or None when it is out of view.
#[allow(clippy::too_many_arguments)]
fn band(
    pose: &CameraPose,
    k: &Intrinsics,
    a: Vector3<f64>,
    b: Vector3<f64>,
    p0: Vector3<f64>,
    u: Vector3<f64>,
    radius: f64,
    far_m: f64,
) -> Option<Band> {
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let (a, b) = clip_depth(a, b, NEAR_M, far_m + radius)?;
    let (mut u_lo, mut u_hi, mut v_lo, mut v_hi) = (w, 0.0f64, h, 0.0f64);
    let mut behind = false;
    for end in [a, b] {
        for corner in 0..8 {
            let off = Vector3::new(
                if corner & 1 == 0 { -radius } else { radius },
                if corner & 2 == 0 { -radius } else { radius },
                if corner & 4 == 0 { -radius } else { radius },
            );
            match k
                .project(&(end + off))
                .filter(|_| end.z + off.z > 0.5 * NEAR_M)
            {
                Some(p) => {
                    u_lo = u_lo.min(p.x);
                    u_hi = u_hi.max(p.x);
                    v_lo = v_lo.min(p.y);
                    v_hi = v_hi.max(p.y);
                }
                None => behind = true,
            }
        }
    }
    if behind {
        // Part of the box reaches behind the camera: it may cover any pixel.
        (u_lo, u_hi, v_lo, v_hi) = (0.0, w, 0.0, h);
    }
    let clamp_px = |v: f64, max: f64| v.clamp(0.0, max) as usize;
    let (x0, x1) = (clamp_px(u_lo.floor(), w), clamp_px(u_hi.ceil(), w));
    let (y0, y1) = (clamp_px(v_lo.floor(), h), clamp_px(v_hi.ceil(), h));
    if x0 >= x1 || y0 >= y1 {
        return None;
    }
    Some(Band {
        x0,
        x1,
        y0,
        y1,
        planes: silhouette_planes(pose, k, p0, u, radius),
    })
}

/// The cylinders that can appear in this frame, with their pixel bands; the seabed
/// beside each is shadowed by `shadow` (None: off).
pub(super) fn prepare_segments(
    out: &mut Vec<Segment>,
    pipe: &PipeShape,
    seabed_z_m: f64,
    pose: &CameraPose,
    k: &Intrinsics,
    far_m: f64,
    shadow: Option<ShadowModel>,
) {
    out.clear();
    let r = pipe.radius_m;
    let axis_height = pipe.axis_height_m();
    let axis_z = seabed_z_m + axis_height;
    let o = pose.origin_enu;
    let reach = SHADOW_REACH_RADII * r;
    let shadow_radius = reach.hypot(axis_height);
    let extensions = joint_extensions(pipe.points_m, r);
    let mut s_start = 0.0;
    for (seg, (ext0, ext1)) in pipe.points_m.windows(2).zip(extensions) {
        let p0 = Vector3::new(seg[0][0], seg[0][1], axis_z);
        let p1 = Vector3::new(seg[1][0], seg[1][1], axis_z);
        let length = (p1 - p0).norm();
        let start = s_start;
        s_start += length;
        if length <= 0.0 {
            continue;
        }
        let u = (p1 - p0) / length;
        let n = Vector3::new(-u.y, u.x, 0.0);
        let a = pose.to_optical(&(p0 - u * ext0));
        let b = pose.to_optical(&(p1 + u * ext1));
        let rel = o - p0;
        let (wu, wn, wz) = (rel.dot(&u), rel.dot(&n), rel.z);
        let c = wn * wn + wz * wz - r * r;
        if c <= 0.0 {
            continue;
        }
        let Some(pipe_band) = band(pose, k, a, b, p0, u, r, far_m) else {
            continue;
        };
        // The shadow lies in a strip of the seabed along the axis: its box is that
        // of the wider cylinder, its rows are narrowed to between the strip's edges.
        let shadow_band = shadow
            .and_then(|_| band(pose, k, a, b, p0, u, shadow_radius, far_m))
            .map(|b| Band {
                planes: strip_planes(pose, k, Vector3::new(p0.x, p0.y, seabed_z_m), u, reach),
                ..b
            });
        out.push(Segment {
            pipe: pipe_band,
            shadow: shadow_band,
            ux: u.x as f32,
            uy: u.y as f32,
            nx: n.x as f32,
            ny: n.y as f32,
            wu: wu as f32,
            wn: wn as f32,
            wz: wz as f32,
            c: c as f32,
            s_min: -ext0 as f32,
            s_max: (length + ext1) as f32,
            s_start: start as f32,
            axis_height: axis_height as f32,
            inv_r: (1.0 / r) as f32,
            shadow_model: shadow.unwrap_or(ShadowModel {
                a: 0.0,
                b: 1.0,
                edge: 0.0,
                gain: 0.0,
            }),
        });
    }
}

/// The image half-planes bounded by the images of the two lines on the seabed
/// `reach` to either side of the axis (through `p` on the seabed, along unit `u`):
/// together they hold the image of the strip between them.
fn strip_planes(
    pose: &CameraPose,
    k: &Intrinsics,
    p: Vector3<f64>,
    u: Vector3<f64>,
    reach: f64,
) -> Option<[[f32; 3]; 2]> {
    let o = pose.origin_enu;
    if o.z <= p.z {
        return None;
    }
    let side = Vector3::new(-u.y, u.x, 0.0) * reach;
    Some([side, -side].map(|off| {
        let mut n = (p + off - o).cross(&u);
        if n.dot(&(p - o)) < 0.0 {
            n = -n;
        }
        image_half_plane(pose, k, &n)
    }))
}

/// The image half-plane a x + b y + c >= 0 of the rays d with n . d >= 0 (n a world
/// plane normal through the camera centre).
fn image_half_plane(pose: &CameraPose, k: &Intrinsics, n: &Vector3<f64>) -> [f32; 3] {
    let n = pose.world_from_optical.inverse_transform_vector(n);
    let (a, b) = (n.x / k.fx_px, n.y / k.fy_px);
    [a as f32, b as f32, (n.z - a * k.cx_px - b * k.cy_px) as f32]
}

/// The image half-planes bounded by the silhouette lines of the infinite cylinder
/// (axis through `p0` along unit `u`, radius `r`) from a camera outside it.
fn silhouette_planes(
    pose: &CameraPose,
    k: &Intrinsics,
    p0: Vector3<f64>,
    u: Vector3<f64>,
    r: f64,
) -> Option<[[f32; 3]; 2]> {
    let o = pose.origin_enu;
    let rel = o - p0;
    let perp = rel - u * rel.dot(&u);
    let d = perp.norm();
    if d <= r * (1.0 + 1e-9) {
        return None;
    }
    let w_hat = perp / d;
    let v_hat = u.cross(&w_hat);
    let beta = (r / d).clamp(-1.0, 1.0).acos();
    Some([1.0, -1.0].map(|side: f64| {
        let touch = p0 + (w_hat * beta.cos() + v_hat * (side * beta.sin())) * r;
        let mut n = (touch - o).cross(&u);
        if n.dot(&(p0 - o)) < 0.0 {
            n = -n;
        }
        image_half_plane(pose, k, &n)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraConfig;
    use nalgebra::UnitQuaternion;

    #[test]
    fn sky_blocked_by_a_pipe_on_the_seabed() {
        let r = 0.3f32;
        // Resting on the seabed (axis at r): touching the side hides half the sky.
        assert!((sky_blocked(r, r, r) - 0.5).abs() < 1e-6);
        assert!((sky_blocked(2.0 * r, r, r) - 0.2).abs() < 1e-6);
        assert!(sky_blocked(8.0 * r, r, r) < 0.02);
        assert_eq!(sky_blocked(-2.0 * r, r, r), sky_blocked(2.0 * r, r, r));
        // Half buried: the bump hides (1 - cos(asin(r / delta))) / 2.
        let expect = (1.0 - (0.5f32).asin().cos()) / 2.0;
        assert!((sky_blocked(2.0 * r, 0.0, r) - expect).abs() < 1e-6);
        // Under the pipe, and far above it.
        assert_eq!(sky_blocked(0.1, 0.0, r), 1.0);
        assert!(sky_blocked(0.0, 10.0, r) > 0.0 && sky_blocked(0.0, 10.0, r) < 0.04);
    }

    #[test]
    fn shadow_model_follows_the_sky_fraction_and_fades_out() {
        let r = 0.3;
        for burial in [0.0, 0.1, 0.25, 0.5, 0.75, 0.9] {
            let h = r * (1.0 - 2.0 * burial);
            let m = ShadowModel::new(r, h, 1.0);
            let contact = (r * r - h * h).max(0.0).sqrt() as f32;
            for k in 0..=100 {
                let near = contact + 0.01 * r as f32;
                let delta = near + (4.0 * r as f32 - near) * k as f32 / 100.0;
                let exact = sky_blocked(delta, h as f32, r as f32);
                let model = m.blocked(delta);
                assert!(
                    (exact - model).abs() < 0.03,
                    "burial {burial} delta {delta}: {exact} vs {model}"
                );
            }
            // Faded to nothing at the reach, darkest at the pipe.
            assert!((m.kept(4.0 * r as f32) - 1.0).abs() < 1e-6);
            assert!(m.kept(contact + 0.01) < m.kept(2.0 * r as f32));
            assert_eq!(m.kept(-0.5), m.kept(0.5));
        }
        // Resting on the seabed the model is exact.
        let m = ShadowModel::new(r, r, 1.0);
        for delta in [0.05f32, 0.3, 0.6, 1.0] {
            assert!((m.blocked(delta) - sky_blocked(delta, 0.3, 0.3)).abs() < 1e-5);
        }
        assert_eq!(ShadowModel::new(r, r, 0.0).kept(0.1), 1.0);
    }

    #[test]
    fn depth_clipping() {
        let a = Vector3::new(0.0, 0.0, -1.0);
        let b = Vector3::new(0.0, 2.0, 3.0);
        let (p, q) = clip_depth(a, b, 1.0, 2.0).expect("overlaps");
        assert!((p - Vector3::new(0.0, 1.0, 1.0)).norm() < 1e-12);
        assert!((q - Vector3::new(0.0, 1.5, 2.0)).norm() < 1e-12);
        assert!(clip_depth(a, b, 4.0, 5.0).is_none());
        let flat = Vector3::new(1.0, 0.0, 3.0);
        assert!(clip_depth(flat, flat + Vector3::x(), 1.0, 2.0).is_none());
        assert!(clip_depth(flat, flat + Vector3::x(), 1.0, 5.0).is_some());
    }

    #[test]
    fn bend_extensions_close_the_outer_side() {
        let e = joint_extensions(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]], 0.5);
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].0, 0.0);
        assert!((e[0].1 - 0.5).abs() < 1e-12 && (e[1].0 - 0.5).abs() < 1e-12);
        assert_eq!(e[2].1, 0.0);
        let straight = joint_extensions(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], 0.5);
        assert!(straight[0].1.abs() < 1e-12);
    }

    #[test]
    fn segments_behind_the_camera_are_culled_and_a_ray_hits_the_top() {
        let config = CameraConfig {
            pitch_down_deg: 90.0,
            position_m: [0.0; 3],
            ..CameraConfig::default()
        };
        let k = config.intrinsics();
        // 3 m above a pipe along x; one segment ahead of the view, one far behind.
        let pose = CameraPose::new(
            &config,
            &Default::default(),
            Vector3::new(0.0, 0.0, -5.0),
            UnitQuaternion::identity(),
        );
        let points = [[-5.0, 0.0], [5.0, 0.0], [5.0, -100.0]];
        let pipe = PipeShape {
            points_m: &points,
            radius_m: 0.25,
            burial_fraction: 0.0,
        };
        let mut segs = Vec::new();
        let shadow = ShadowModel::new(0.25, 0.25, 1.0);
        prepare_segments(&mut segs, &pipe, -8.0, &pose, &k, 100.0, Some(shadow));
        assert_eq!(segs.len(), 1, "the far segment is outside the view");
        let s = segs[0];
        let b = s.pipe;
        assert!(b.x0 < 160 && b.x1 > 160 && b.y0 == 0 && b.y1 == 240);
        // Straight down hits the top of the pipe 2.5 m below, facing up.
        let hit = s.hit(0.0, 0.0, -1.0, 3.0).expect("hit");
        assert!((hit.t - 2.5).abs() < 1e-5, "{}", hit.t);
        assert!((hit.normal_z - 1.0).abs() < 1e-5);
        assert!((hit.normal_dot_ray + 1.0).abs() < 1e-5);
        // Straight down the pipe runs up the image centre: the span of a row is the
        // pipe's width (0.25 m at 2.75 m, fx 228.5: +/- 20.8 px) and a pixel of margin.
        let (lo, hi) = s.pipe.span(120);
        let (shadow_lo, shadow_hi) = s.shadow.expect("shadow on").span(120);
        assert!(shadow_lo < lo && shadow_hi > hi);
        assert!(
            (137..=139).contains(&lo) && (181..=183).contains(&hi),
            "{lo} {hi}"
        );
        // Beside the pipe the ray misses; the seabed in front hides it.
        assert!(s.hit(0.2, 0.0, -1.0, 3.0).is_some());
        assert!(s.hit(0.0, 0.2, -1.0, 3.0).is_none());
        assert!(s.hit(0.0, 0.0, -1.0, 2.0).is_none());
    }
}
