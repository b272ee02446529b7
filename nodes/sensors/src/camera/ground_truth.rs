//! The pipe's true centre line in the image, in the form the reward's Hough transform
//! reports it, so the reward extraction can be checked and a reward can be computed
//! without image processing.

use super::projection::{CameraPose, Intrinsics};
use super::scene::{NEAR_M, PipeShape, clip_depth};
use nalgebra::{Vector2, Vector3};

/// A projected centre line shorter than this inside the image does not count as seen,
/// px.
pub const MIN_VISIBLE_PX: f64 = 3.0;

/// The projection of the pipe's axis into the image, as the OpenCV `HoughLines` line
/// x cos(theta) + y sin(theta) = rho, with x right and y down from the top-left
/// corner of the top-left pixel (so pixel (i, j) has its centre at (i + 0.5, j + 0.5);
/// for pixel-index coordinates subtract 0.5 (cos(theta) + sin(theta)) from rho).
/// theta is in [0, pi) and rho may be negative.
///
/// The segment used is the visible one nearest to where the optical axis meets the
/// seabed, or the longest visible one when the axis does not meet it. The line is
/// its axis line at the drawn axis height; `visible` is false (and rho, theta are 0)
/// when no segment's axis projects into the image for at least [`MIN_VISIBLE_PX`]
/// within the visibility range of the water.
///
/// Under perspective the middle of a thick pipe's two edges in the image (what an
/// edge-based extraction finds) lies slightly off its axis line: for a 0.6 m pipe
/// about 1 px when the camera is 2.7 m up and 1 m to the side, 6 px (1.6 deg) at
/// 1.2 m up; 0 straight above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    pub visible: bool,
    pub rho_px: f64,
    pub theta_rad: f64,
}

impl GroundTruth {
    /// Nothing of the pipe in view.
    pub const NOT_VISIBLE: GroundTruth = GroundTruth {
        visible: false,
        rho_px: 0.0,
        theta_rad: 0.0,
    };
}

/// Clips the 2-D segment p-q to the rectangle [0, w] x [0, h] (Liang-Barsky); the
/// length left, px.
fn clipped_length(p: Vector2<f64>, q: Vector2<f64>, w: f64, h: f64) -> f64 {
    let d = q - p;
    let (mut l0, mut l1) = (0.0f64, 1.0f64);
    for (num, den) in [(p.x, d.x), (w - p.x, -d.x), (p.y, d.y), (h - p.y, -d.y)] {
        // Inside while num + l * den >= 0.
        if den.abs() < 1e-12 {
            if num < 0.0 {
                return 0.0;
            }
        } else {
            let l = -num / den;
            if den > 0.0 {
                l0 = l0.max(l);
            } else {
                l1 = l1.min(l);
            }
        }
    }
    if l0 < l1 { (l1 - l0) * d.norm() } else { 0.0 }
}

/// Distance from point p to segment a-b, 2-D.
fn point_segment_distance(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-12)).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// The image line through the projections of two optical-frame points (either may
/// be behind the camera): the plane through the camera centre and both points, met
/// with the image plane. None when the line passes through the camera centre.
pub(super) fn image_line(k: &Intrinsics, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<(f64, f64)> {
    let n = a.cross(b);
    let (la, lb) = (n.x / k.fx_px, n.y / k.fy_px);
    let lc = n.z - la * k.cx_px - lb * k.cy_px;
    let norm = la.hypot(lb);
    if norm < 1e-12 * n.norm().max(1e-300) {
        return None;
    }
    let (mut theta, mut rho) = (lb.atan2(la), -lc / norm);
    if theta < 0.0 {
        theta += std::f64::consts::PI;
        rho = -rho;
    }
    if theta >= std::f64::consts::PI {
        theta -= std::f64::consts::PI;
        rho = -rho;
    }
    Some((rho, theta))
}

/// The ground truth for a camera at `pose` over a seabed at `seabed_z_m` (world ENU z)
/// with `pipe` on it, drawn up to path length `far_m`.
pub(super) fn ground_truth(
    pose: &CameraPose,
    k: &Intrinsics,
    pipe: &PipeShape,
    seabed_z_m: f64,
    far_m: f64,
) -> GroundTruth {
    let o = pose.origin_enu;
    if o.z <= seabed_z_m {
        return GroundTruth::NOT_VISIBLE;
    }
    let axis_z = seabed_z_m + pipe.axis_height_m();
    let forward = pose.world_from_optical * Vector3::z();
    let anchor = (forward.z < -1e-9).then(|| {
        let t = (seabed_z_m - o.z) / forward.z;
        Vector2::new(o.x + t * forward.x, o.y + t * forward.y)
    });
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    // (score, lower is better; the segment's optical-frame end points)
    let mut best: Option<(f64, Vector3<f64>, Vector3<f64>)> = None;
    for seg in pipe.points_m.windows(2) {
        let a = pose.to_optical(&Vector3::new(seg[0][0], seg[0][1], axis_z));
        let b = pose.to_optical(&Vector3::new(seg[1][0], seg[1][1], axis_z));
        let Some((ca, cb)) = clip_depth(a, b, NEAR_M, far_m) else {
            continue;
        };
        let (Some(pa), Some(pb)) = (k.project(&ca), k.project(&cb)) else {
            continue;
        };
        let length = clipped_length(pa, pb, w, h);
        if length < MIN_VISIBLE_PX {
            continue;
        }
        let score = match anchor {
            Some(p) => point_segment_distance(p, Vector2::from(seg[0]), Vector2::from(seg[1])),
            None => -length,
        };
        if best.is_none_or(|(s, _, _)| score < s) {
            best = Some((score, a, b));
        }
    }
    best.and_then(|(_, a, b)| image_line(k, &a, &b)).map_or(
        GroundTruth::NOT_VISIBLE,
        |(rho_px, theta_rad)| GroundTruth {
            visible: true,
            rho_px,
            theta_rad,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics::from_fov(320, 240, 70.0)
    }

    #[test]
    fn lines_through_known_points() {
        let k = k();
        // A vertical image line through the centre column: x = 160, theta 0.
        let (rho, theta) = image_line(
            &k,
            &Vector3::new(0.0, -1.0, 3.0),
            &Vector3::new(0.0, 1.0, 5.0),
        )
        .expect("line");
        assert!(
            theta.abs() < 1e-12 && (rho - 160.0).abs() < 1e-9,
            "{rho} {theta}"
        );
        // A horizontal line through the centre row: y = 120, theta pi/2.
        let (rho, theta) = image_line(
            &k,
            &Vector3::new(-1.0, 0.0, 3.0),
            &Vector3::new(2.0, 0.0, 4.0),
        )
        .expect("line");
        assert!((theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((rho - 120.0).abs() < 1e-9);
        // Lines left of the origin: theta stays in [0, pi), rho takes the sign.
        let p = |u: f64, v: f64| k.ray(u, v) * 2.0;
        for (q0, q1, negative) in [
            ((-10.0, 0.0), (-12.0, 100.0), true),
            ((-10.0, 0.0), (-8.0, 100.0), false),
        ] {
            let (rho, theta) = image_line(&k, &p(q0.0, q0.1), &p(q1.0, q1.1)).expect("line");
            assert!((0.0..std::f64::consts::PI).contains(&theta), "{theta}");
            for (u, v) in [q0, q1] {
                assert!((u * theta.cos() + v * theta.sin() - rho).abs() < 1e-9);
            }
            assert_eq!(rho < 0.0, negative, "{rho} {theta}");
        }
        // Points behind the camera give the same line as their mirror in front.
        let front = image_line(&k, &p(50.0, 10.0), &p(70.0, 200.0)).expect("line");
        let behind = image_line(&k, &p(50.0, 10.0), &(-p(70.0, 200.0))).expect("line");
        assert!((front.0 - behind.0).abs() < 1e-9 && (front.1 - behind.1).abs() < 1e-12);
        assert!(
            image_line(
                &k,
                &Vector3::new(0.0, 0.0, 1.0),
                &Vector3::new(0.0, 0.0, 2.0)
            )
            .is_none()
        );
    }

    #[test]
    fn clipping_to_the_image() {
        let (w, h) = (320.0, 240.0);
        let l = clipped_length(
            Vector2::new(-100.0, 120.0),
            Vector2::new(420.0, 120.0),
            w,
            h,
        );
        assert!((l - 320.0).abs() < 1e-9);
        let l = clipped_length(Vector2::new(10.0, 10.0), Vector2::new(20.0, 10.0), w, h);
        assert!((l - 10.0).abs() < 1e-9);
        assert_eq!(
            clipped_length(Vector2::new(-10.0, -5.0), Vector2::new(-1.0, 300.0), w, h),
            0.0
        );
        let d = point_segment_distance(
            Vector2::new(1.0, 2.0),
            Vector2::zeros(),
            Vector2::new(4.0, 0.0),
        );
        assert!((d - 2.0).abs() < 1e-12);
    }
}
