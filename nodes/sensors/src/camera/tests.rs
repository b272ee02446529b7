//! The renderer against independent geometry: the ground truth equals a projection
//! written out by hand from yaw and camera pitch, and the pipe pixels of a clean
//! render lie on that line.

use super::*;
use auv_sim::scenario::PipeSpec;
use auv_sim::world::PipelineField;
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

const SEABED_DEPTH_M: f64 = 8.0;
const PIPE_RGB: [f64; 3] = [0.9, 0.1, 0.1];

fn field(points_m: Vec<[f64; 2]>, burial_fraction: f64) -> PipelineField {
    PipelineField {
        seabed_depth_m: SEABED_DEPTH_M,
        pipe: PipeSpec {
            points_m,
            diameter_m: 0.6,
            color_rgb: PIPE_RGB,
            burial_fraction,
        },
    }
}

fn straight() -> PipelineField {
    field(vec![[-50.0, 0.0], [80.0, 0.0]], 0.0)
}

/// Linear, noise-free, sharp: a pixel is the albedo its centre ray meets.
fn clean_config() -> CameraConfig {
    CameraConfig {
        noise_std_dn: 0.0,
        blur_sigma_px: 0.0,
        gamma: 1.0,
        ..CameraConfig::default()
    }
}

fn level(yaw_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad)
}

/// (rho, theta) of the line through two image points, OpenCV convention.
fn hough_of(p: Vector2<f64>, q: Vector2<f64>) -> (f64, f64) {
    let d = (q - p).normalize();
    let n = Vector2::new(-d.y, d.x);
    let (mut rho, mut theta) = (n.dot(&p), n.y.atan2(n.x));
    if theta < 0.0 {
        theta += PI;
        rho = -rho;
    }
    if theta >= PI {
        theta -= PI;
        rho = -rho;
    }
    (rho, theta)
}

/// The image of the pipe axis for a level vehicle, by hand: camera axes from the
/// heading and the mount pitch, pinhole projection of two axis points.
fn analytic_line(
    config: &CameraConfig,
    position: Vector3<f64>,
    yaw_rad: f64,
    axis_a: Vector3<f64>,
    axis_b: Vector3<f64>,
) -> (f64, f64) {
    let forward = Vector3::new(yaw_rad.cos(), yaw_rad.sin(), 0.0);
    let left = Vector3::new(-yaw_rad.sin(), yaw_rad.cos(), 0.0);
    let up = Vector3::z();
    let [mx, my, mz] = config.position_m;
    let centre = position + forward * mx - left * my - up * mz;
    let alpha = config.pitch_down_deg.to_radians();
    let z_axis = forward * alpha.cos() - up * alpha.sin();
    let x_axis = -left;
    let y_axis = z_axis.cross(&x_axis);
    let f = 0.5 * f64::from(config.width) / (0.5 * config.horizontal_fov_deg.to_radians()).tan();
    let (cx, cy) = (
        0.5 * f64::from(config.width),
        0.5 * f64::from(config.height),
    );
    let project = |p: Vector3<f64>| {
        let r = p - centre;
        let z = z_axis.dot(&r);
        assert!(z > 0.0, "analytic points must be in front");
        Vector2::new(cx + f * x_axis.dot(&r) / z, cy + f * y_axis.dot(&r) / z)
    };
    hough_of(project(axis_a), project(axis_b))
}

/// The middle of the pipe's two silhouette lines at image row y: the images of the
/// lines where the planes through the camera centre touch the (unburied) cylinder.
fn silhouette_mid_x(
    pose: &CameraPose,
    k: &Intrinsics,
    axis_point: Vector3<f64>,
    axis_dir: Vector3<f64>,
    radius: f64,
    y: f64,
) -> f64 {
    let w = pose.origin_enu - axis_point;
    let w_perp = w - axis_dir * w.dot(&axis_dir);
    let d = w_perp.norm();
    let (w_hat, v_hat) = (w_perp / d, axis_dir.cross(&(w_perp / d)));
    let beta = (radius / d).acos();
    let x_at = |sign: f64| {
        let t = axis_point + (w_hat * beta.cos() + v_hat * sign * beta.sin()) * radius;
        let a = pose.to_optical(&t);
        let b = pose.to_optical(&(t + axis_dir * 10.0));
        let (pa, pb) = (k.project(&a).expect("front"), k.project(&b).expect("front"));
        pa.x + (pb.x - pa.x) * (y - pa.y) / (pb.y - pa.y)
    };
    0.5 * (x_at(1.0) + x_at(-1.0))
}

fn is_pipe(px: &[u8]) -> bool {
    // Pipe (230, 26, 26) against sand (140, 128, 102) in a linear clean render.
    px[0] > 180 && px[1] < 77
}

/// The rendered pipe's centre line against a (rho, theta) line.
struct Fit {
    /// Perpendicular distance of the fitted line from (rho, theta) at the centroid of
    /// the midpoints, px.
    offset_px: f64,
    angle_deg: f64,
    /// Per-row midpoints (x, y) of the pipe pixels, and their centroid.
    points: Vec<(f64, f64)>,
    centroid: (f64, f64),
}

/// Least-squares line x = a y + b through the per-row midpoints of the pipe pixels,
/// compared with (rho, theta); rows where the pipe touches the image side are left
/// out.
fn fit_rows(image: &[u8], width: usize, rho: f64, theta: f64) -> Fit {
    let mut points = Vec::new();
    for (j, row) in image.chunks_exact(3 * width).enumerate() {
        let cols: Vec<usize> = (0..width)
            .filter(|&i| is_pipe(&row[3 * i..3 * i + 3]))
            .collect();
        if let (Some(&first), Some(&last)) = (cols.first(), cols.last()) {
            assert_eq!(
                last - first + 1,
                cols.len(),
                "row {j}: pipe pixels not contiguous"
            );
            if first > 0 && last + 1 < width && cols.len() >= 2 {
                points.push(((first + last + 1) as f64 / 2.0, j as f64 + 0.5));
            }
        }
    }
    assert!(points.len() > 20, "too few pipe rows: {}", points.len());
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let syy: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.1 - my) * (p.0 - mx)).sum();
    let slope = sxy / syy;
    let (c, s) = (theta.cos(), theta.sin());
    // Direction of the fitted line (slope, 1) against the truth's (s, -c) (up to sign).
    let mut angle = (slope.atan2(1.0) - s.atan2(-c)).rem_euclid(PI);
    if angle > FRAC_PI_2 {
        angle = PI - angle;
    }
    Fit {
        offset_px: (mx * c + my * s - rho).abs(),
        angle_deg: angle.to_degrees(),
        points,
        centroid: (mx, my),
    }
}

/// The pipe's pixels lie on the line (rho, theta) within 1 px and 1 deg.
fn assert_pipe_on_line(image: &[u8], config: &CameraConfig, rho: f64, theta: f64) {
    let fit = fit_rows(image, config.width as usize, rho, theta);
    assert!(
        fit.offset_px < 1.0 && fit.angle_deg < 1.0,
        "{:.3} {:.3}",
        fit.offset_px,
        fit.angle_deg
    );
}

fn render(
    config: &CameraConfig,
    appearance: &Appearance,
    field: &PipelineField,
    position: Vector3<f64>,
    attitude: UnitQuaternion<f64>,
    seed: u64,
) -> (Vec<u8>, GroundTruth) {
    let mut r = Renderer::new(config, appearance).expect("renderer");
    let mut image = Vec::new();
    let truth = r.render(field, position, attitude, seed, &mut image);
    assert_eq!(image.len(), (config.width * config.height * 3) as usize);
    assert_eq!(truth, r.ground_truth(field, position, attitude));
    (image, truth)
}

#[test]
fn straight_pipe_from_known_poses_matches_analytic_and_rendered_lines() {
    let config = clean_config();
    let appearance = Appearance::clean();
    let f = straight();
    let axis_z = -SEABED_DEPTH_M + 0.3;
    // (east, north, depth, yaw in degrees)
    let poses = [
        (0.0, 0.0, 5.0, 0.0),  // above the pipe, along it
        (0.0, 1.0, 5.0, 0.0),  // 1 m to the left (north)
        (0.0, -1.5, 5.0, 0.0), // 1.5 m to the right
        (0.0, 0.0, 5.0, 30.0), // yawed 30 degrees
        (3.0, -0.5, 5.0, -20.0),
        (0.0, 0.3, 6.5, 0.0),   // 1.2 m above the seabed
        (0.0, -0.4, 3.0, 10.0), // 4.7 m above
        (0.0, 0.0, 2.0, 0.0),   // 5.7 m above
    ];
    for (x, y, depth, yaw_deg) in poses {
        let yaw = f64::to_radians(yaw_deg);
        let position = Vector3::new(x, y, -depth);
        let (image, truth) = render(&config, &appearance, &f, position, level(yaw), 0);
        assert!(truth.visible, "pose {x} {y} {depth} {yaw_deg}");
        let (rho, theta) = analytic_line(
            &config,
            position,
            yaw,
            Vector3::new(x + 4.0, 0.0, axis_z),
            Vector3::new(x + 12.0, 0.0, axis_z),
        );
        assert!(
            (truth.rho_px - rho).abs() < 1e-6 && (truth.theta_rad - theta).abs() < 1e-9,
            "pose {x} {y} {depth} {yaw_deg}: truth ({}, {}) vs analytic ({rho}, {theta})",
            truth.rho_px,
            truth.theta_rad
        );
        // A thick pipe's silhouette is centred on the image of its axis only under
        // orthographic projection: with perspective the middle of its two edge lines
        // (what the pixels show) lies off the axis line, by a few px close up. So
        // the pixels are held to the exact silhouette middle within 1 px and 1 deg,
        // and to the truth within 1 px and 1 deg beyond that known gap.
        let r = Renderer::new(&config, &appearance).expect("renderer");
        let (pose, k) = (r.pose(position, level(yaw)), r.intrinsics());
        let axis_point = Vector3::new(x + 4.0, 0.0, axis_z);
        let silhouette = |v: f64| silhouette_mid_x(&pose, &k, axis_point, Vector3::x(), 0.3, v);
        let (rho_s, theta_s) = hough_of(
            Vector2::new(silhouette(0.0), 0.0),
            Vector2::new(silhouette(240.0), 240.0),
        );
        let width = config.width as usize;
        let to_silhouette = fit_rows(&image, width, rho_s, theta_s);
        let to_truth = fit_rows(&image, width, truth.rho_px, truth.theta_rad);
        let worst_row = to_silhouette
            .points
            .iter()
            .map(|&(x, y)| (x - silhouette(y)).abs())
            .fold(0.0, f64::max);
        let (c, s) = (truth.theta_rad.cos(), truth.theta_rad.sin());
        let (_, yc) = to_truth.centroid;
        let gap_px = (silhouette(yc) * c + yc * s - truth.rho_px).abs();
        let mut gap_deg = (theta_s - truth.theta_rad).abs().to_degrees();
        if gap_deg > 90.0 {
            gap_deg = 180.0 - gap_deg;
        }
        eprintln!(
            "pose ({x}, {y}, depth {depth}, yaw {yaw_deg}): {} rows; to silhouette middle \
             {:.3} px {:.3} deg (worst row {worst_row:.3} px); to truth {:.3} px {:.3} deg; \
             silhouette-axis gap {gap_px:.3} px {gap_deg:.3} deg",
            to_truth.points.len(),
            to_silhouette.offset_px,
            to_silhouette.angle_deg,
            to_truth.offset_px,
            to_truth.angle_deg,
        );
        assert!(
            to_silhouette.offset_px < 1.0 && to_silhouette.angle_deg < 1.0 && worst_row < 1.0,
            "pose {x} {y} {depth} {yaw_deg}: pixels off the silhouette middle"
        );
        assert!(
            to_truth.offset_px < 1.0 + gap_px && to_truth.angle_deg < 1.0 + gap_deg,
            "pose {x} {y} {depth} {yaw_deg}: pixels off the truth"
        );
    }
}

#[test]
fn half_buried_bend_and_tilted_vehicle_render_on_the_truth() {
    let config = clean_config();
    let appearance = Appearance::clean();
    // The pipeline_bend scenario's pipe, seen along its first leg.
    let f = field(vec![[0.0, 0.0], [30.0, 0.0], [55.0, 43.3]], 0.5);
    let position = Vector3::new(10.0, 0.4, -5.0);
    let (image, truth) = render(&config, &appearance, &f, position, level(0.0), 0);
    let axis_z = -SEABED_DEPTH_M;
    let (rho, theta) = analytic_line(
        &config,
        position,
        0.0,
        Vector3::new(14.0, 0.0, axis_z),
        Vector3::new(20.0, 0.0, axis_z),
    );
    assert!(truth.visible);
    assert!((truth.rho_px - rho).abs() < 1e-6 && (truth.theta_rad - theta).abs() < 1e-9);
    assert_pipe_on_line(&image, &config, rho, theta);

    // Past the bend the second leg is the one under the optical axis.
    let position = Vector3::new(40.0, 17.3, -5.0);
    let yaw = (43.3f64).atan2(25.0);
    let (_, truth) = render(&config, &appearance, &f, position, level(yaw), 0);
    let (rho, theta) = analytic_line(
        &config,
        position,
        yaw,
        Vector3::new(46.0, 0.0 + 43.3 * 16.0 / 25.0, axis_z),
        Vector3::new(50.0, 43.3 * 20.0 / 25.0, axis_z),
    );
    assert!((truth.rho_px - rho).abs() < 1e-6 && (truth.theta_rad - theta).abs() < 1e-9);

    // Rolled and pitched: no hand-written projection, but the pixels still follow the
    // truth.
    let attitude = UnitQuaternion::from_euler_angles(0.08, -0.05, 0.2);
    let (image, truth) = render(
        &config,
        &appearance,
        &straight(),
        Vector3::new(0.0, 0.5, -5.0),
        attitude,
        0,
    );
    assert!(truth.visible);
    assert_pipe_on_line(&image, &config, truth.rho_px, truth.theta_rad);
}

/// A camera tilted off its mount sees the pipe elsewhere, and the truth moves with it:
/// a roll turns the pipe's line in the image by about the roll.
#[test]
fn a_mount_error_moves_the_pipe_in_the_image_and_the_truth_follows() {
    let config = clean_config();
    let nominal = Appearance::clean();
    let mut tilted = nominal.clone();
    tilted.mount_error = MountError {
        pitch_deg: 6.0,
        roll_deg: 8.0,
    };
    let position = Vector3::new(0.0, 0.3, -5.0);
    let (_, before) = render(&config, &nominal, &straight(), position, level(0.0), 0);
    let (image, truth) = render(&config, &tilted, &straight(), position, level(0.0), 0);
    assert!(before.visible && truth.visible);
    let turned = (truth.theta_rad - before.theta_rad).to_degrees();
    assert!(
        (5.0..11.0).contains(&turned.abs()),
        "turned {turned:.2} deg"
    );
    assert_pipe_on_line(&image, &config, truth.rho_px, truth.theta_rad);
}

/// A lens of another field of view (`fov_scale`): the intrinsics the renderer uses
/// and publishes follow it, the pipe's pixels stay on the truth, and a field of view
/// the camera cannot have is refused by name.
#[test]
fn another_lens_changes_the_intrinsics_and_the_pixels_follow() {
    let config = clean_config();
    let mut narrow = Appearance::clean();
    narrow.fov_scale = 0.7;
    let r = Renderer::new(&config, &narrow).expect("renderer");
    let fx = 160.0 / (0.5 * 70.0 * 0.7f64).to_radians().tan();
    assert!(
        (r.intrinsics().fx_px - fx).abs() < 1e-9,
        "{:?}",
        r.intrinsics()
    );
    let position = Vector3::new(0.0, 0.3, -5.0);
    let (_, wide) = render(
        &config,
        &Appearance::clean(),
        &straight(),
        position,
        level(0.0),
        0,
    );
    let (image, truth) = render(&config, &narrow, &straight(), position, level(0.0), 0);
    assert!(
        truth.visible && (truth.rho_px - wide.rho_px).abs() > 5.0,
        "{truth:?} {wide:?}"
    );
    assert_pipe_on_line(&image, &config, truth.rho_px, truth.theta_rad);
    let mut impossible = Appearance::clean();
    impossible.fov_scale = 2.5;
    let e = Renderer::new(&config, &impossible)
        .err()
        .expect("175 deg refused");
    assert!(
        e.to_string().starts_with("appearance.fov_scale: 2.5 makes"),
        "{e}"
    );
}

#[test]
fn pipe_out_of_view_is_not_visible() {
    let config = clean_config();
    let appearance = Appearance::clean();
    let f = field(vec![[0.0, 0.0], [80.0, 0.0]], 0.0);
    for (position, yaw) in [
        (Vector3::new(10.0, 20.0, -5.0), 0.0),      // far to the side
        (Vector3::new(-1.0, 0.0, -5.0), PI),        // at the start, facing away
        (Vector3::new(10.0, 6.0, -5.0), FRAC_PI_2), // 6 m north, facing north
    ] {
        let (image, truth) = render(&config, &appearance, &f, position, level(yaw), 0);
        assert_eq!(truth, GroundTruth::NOT_VISIBLE, "{position} {yaw}");
        assert!(
            !image.chunks_exact(3).any(is_pipe),
            "{position} {yaw}: pipe pixels"
        );
    }
    // Below the seabed nothing is visible either.
    let (_, truth) = render(
        &config,
        &appearance,
        &f,
        Vector3::new(5.0, 0.0, -9.0),
        level(0.0),
        0,
    );
    assert!(!truth.visible);
}

#[test]
fn seeds_make_frames_reproducible_and_noise_differ() {
    let config = CameraConfig::default();
    let mut appearance = Appearance::default();
    appearance.light.lamp_intensity = 2.0;
    appearance.marine_snow.density_per_m3 = 20.0;
    let f = straight();
    let (position, attitude) = (Vector3::new(2.0, 0.5, -5.0), level(0.1));
    let (a, truth_a) = render(&config, &appearance, &f, position, attitude, 42);
    let (b, truth_b) = render(&config, &appearance, &f, position, attitude, 42);
    assert_eq!(a, b);
    assert_eq!(truth_a, truth_b);
    // One renderer, many frames: the same again.
    let mut r = Renderer::new(&config, &appearance).expect("renderer");
    let mut c = Vec::new();
    for seed in [1, 2, 42] {
        r.render(&f, position, attitude, seed, &mut c);
    }
    assert_eq!(a, c);
    let (d, _) = render(&config, &appearance, &f, position, attitude, 43);
    let differing = a.iter().zip(&d).filter(|(x, y)| x != y).count();
    assert!(differing > a.len() / 2, "only {differing} bytes differ");
    let mean_abs = a
        .iter()
        .zip(&d)
        .map(|(x, y)| (i32::from(*x) - i32::from(*y)).abs())
        .sum::<i32>() as f64
        / a.len() as f64;
    assert!(mean_abs < 4.0, "noise too strong: {mean_abs}");
    // Another episode's appearance moves the snow and the sediment.
    let (e, _) = render(
        &config,
        &appearance.for_episode(5),
        &f,
        position,
        attitude,
        42,
    );
    assert_ne!(a, e);
}

#[test]
fn water_effects_act_as_parameterised() {
    let config = clean_config();
    let f = straight();
    let position = Vector3::new(0.0, 3.0, -5.0);
    let mean_of_rows = |image: &[u8], rows: std::ops::Range<usize>, c: usize| {
        let w = config.width as usize;
        let px: Vec<f64> = rows
            .flat_map(|j| (0..w).map(move |i| 3 * (j * w + i) + c))
            .map(|k| f64::from(image[k]))
            .collect();
        px.iter().sum::<f64>() / px.len() as f64
    };
    // Attenuation only: the far seabed (top rows) loses red faster than blue.
    let mut a = Appearance::clean();
    a.water.attenuation_per_m = [0.4, 0.1, 0.05];
    let (image, _) = render(&config, &a, &f, position, level(0.0), 0);
    let (near_r, far_r) = (
        mean_of_rows(&image, 230..240, 0),
        mean_of_rows(&image, 0..10, 0),
    );
    let (near_b, far_b) = (
        mean_of_rows(&image, 230..240, 2),
        mean_of_rows(&image, 0..10, 2),
    );
    assert!(
        far_r / near_r < 0.3 && far_b / near_b > 0.5,
        "{near_r} {far_r} {near_b} {far_b}"
    );
    // Backscatter: distant pixels approach the veiling colour.
    a.backscatter.strength = 1.0;
    a.backscatter.color_rgb = [0.0, 0.5, 0.6];
    let (image, _) = render(&config, &a, &f, position, level(0.0), 0);
    assert!(mean_of_rows(&image, 0..10, 1) > mean_of_rows(&image, 230..240, 1) * 0.9);
    // Above the horizon: exactly the encoded veiling colour.
    let up = CameraConfig {
        pitch_down_deg: -20.0,
        ..clean_config()
    };
    let (image, _) = render(&up, &a, &f, position, level(0.0), 0);
    let veil: Vec<u8> = [0.0f64, 0.5, 0.6]
        .iter()
        .map(|v| (v * 255.0 + 0.5) as u8)
        .collect();
    assert_eq!(&image[..3], &veil[..]);
    // Colour cast scales the channels of the final image.
    let mut cast = Appearance::clean();
    cast.color_cast_rgb = [0.5, 1.0, 1.0];
    let (plain, _) = render(&config, &Appearance::clean(), &f, position, level(0.0), 0);
    let (tinted, _) = render(&config, &cast, &f, position, level(0.0), 0);
    let k = 3 * (240 * 320 - 1);
    assert!((i32::from(tinted[k]) - i32::from(plain[k]) / 2).abs() <= 1);
    assert_eq!(tinted[k + 1], plain[k + 1]);
    // Down-welling light falls off with depth: a deeper seabed is darker.
    let mut lit = Appearance::clean();
    lit.light.ambient_rgb = [0.0; 3];
    lit.light.surface_irradiance_rgb = [1.0; 3];
    let deep = PipelineField {
        seabed_depth_m: 20.0,
        ..straight()
    };
    let (shallow_img, _) = render(&config, &lit, &f, position, level(0.0), 0);
    let (deep_img, _) = render(
        &config,
        &lit,
        &deep,
        Vector3::new(0.0, 3.0, -17.0),
        level(0.0),
        0,
    );
    assert!(mean_of_rows(&deep_img, 200..240, 0) < 0.2 * mean_of_rows(&shallow_img, 200..240, 0));
}

#[test]
fn pipe_shadow_and_lamp_act_as_parameterised() {
    let config = clean_config();
    let f = straight();
    // Straight down from 2.7 m above the pipe: the pipe runs up the image centre.
    let down = CameraConfig {
        pitch_down_deg: 90.0,
        ..clean_config()
    };
    let position = Vector3::new(0.0, 0.0, -5.0);
    let seabed_at = |image: &[u8], i: usize| f64::from(image[3 * (120 * 320 + i) + 1]);
    let mut shadowed = Appearance::clean();
    shadowed.light.pipe_occlusion = 1.0;
    let (image, _) = render(&down, &shadowed, &f, position, level(0.0), 0);
    let (plain, _) = render(&down, &Appearance::clean(), &f, position, level(0.0), 0);
    // Beside the pipe (about 30 px off the centre line) the seabed is darker than
    // far away, and only the shadow changed it.
    let (beside, far) = (seabed_at(&image, 160 + 32), seabed_at(&image, 10));
    assert!(beside < 0.85 * far, "beside {beside} far {far}");
    assert_eq!(far, seabed_at(&plain, 10));
    assert_eq!(seabed_at(&plain, 160 + 32), far);
    // A lamp lights the near seabed more than the far one.
    let mut lamp = Appearance::clean();
    lamp.light.ambient_rgb = [0.0; 3];
    lamp.light.lamp_intensity = 4.0;
    let (image, _) = render(
        &config,
        &lamp,
        &f,
        Vector3::new(0.0, 3.0, -5.0),
        level(0.0),
        0,
    );
    let green = |j: usize| f64::from(image[3 * (j * 320 + 160) + 1]);
    assert!(
        green(230) > 2.0 * green(20) && green(230) > 20.0,
        "{} {}",
        green(230),
        green(20)
    );
}

#[test]
fn default_look_shows_the_pipe_in_every_effect_on() {
    // All effects on, the pipeline_straight start pose: the pipe still stands out
    // along the true centre line (what the reward's Canny and Hough rely on).
    let config = CameraConfig::default();
    let f = straight();
    let position = Vector3::new(0.0, 1.0, -5.0);
    let (image, truth) = render(&config, &Appearance::default(), &f, position, level(0.0), 7);
    assert!(truth.visible);
    let (on, off) = redness_on_and_off_the_pipe(&config, &image, &truth);
    assert!(on > off + 20.0, "pipe redness {on:.1} vs seabed {off:.1}");
}

/// Mean red minus blue of `image` within 3 px of the true centre line, and beyond
/// 60 px of it.
fn redness_on_and_off_the_pipe(
    config: &CameraConfig,
    image: &[u8],
    truth: &GroundTruth,
) -> (f64, f64) {
    let w = config.width as usize;
    let (c, s) = (truth.theta_rad.cos(), truth.theta_rad.sin());
    let (mut on, mut off) = ((0.0, 0), (0.0, 0));
    for j in 0..config.height as usize {
        for i in 0..w {
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            let d = (x * c + y * s - truth.rho_px).abs();
            let k = 3 * (j * w + i);
            let redness = f64::from(image[k]) - f64::from(image[k + 2]);
            if d < 3.0 {
                on = (on.0 + redness, on.1 + 1);
            } else if d > 60.0 {
                off = (off.0 + redness, off.1 + 1);
            }
        }
    }
    (on.0 / f64::from(on.1), off.0 / f64::from(off.1))
}

#[test]
fn pipe_surface_joints_wrap_and_growth_show_where_they_lie() {
    // Straight down from 2.7 m above the pipe along x: the image's rows run along the
    // pipe (the top row ahead of the vehicle), the centre column is the pipe's top.
    let down = CameraConfig {
        pitch_down_deg: 90.0,
        ..clean_config()
    };
    let f = straight();
    let position = Vector3::new(0.0, 0.0, -5.0);
    let plain = Appearance::clean();
    let (base, _) = render(&down, &plain, &f, position, level(0.0), 0);
    // Bands 2 m wide every 4 m from the pipe's start at x = -50 m: centred at
    // x = 0, 4, 8... The camera (0.6 m ahead of the vehicle, 2.1 m above the pipe's
    // top, 27.7 deg half field of view vertically) sees x from -0.5 m (bottom
    // row) to 1.7 m (top row): the centre row (x = 0.6) lies in the band round
    // x = 0, the top rows beyond its end at x = 1.
    let mut jointed = Appearance::clean();
    jointed.pipe.surface.joints = BandsLook {
        spacing_m: 4.0,
        width_m: 2.0,
        color_rgb: [0.1, 0.8, 0.1],
    };
    let (image, _) = render(&down, &jointed, &f, position, level(0.0), 0);
    let green = |image: &[u8], j: usize| image[3 * (j * 320 + 160) + 1];
    assert!(
        green(&image, 120) > green(&base, 120) + 100,
        "joint green {} plain {}",
        green(&image, 120),
        green(&base, 120)
    );
    assert_eq!(green(&image, 5), green(&base, 5));
    // The seabed beside the pipe is untouched.
    assert_eq!(image[3 * (120 * 320 + 10)], base[3 * (120 * 320 + 10)]);
    // Growth covers part of the pipe, not the seabed.
    let mut grown = Appearance::clean();
    grown.pipe.surface.growth = GrowthLook {
        coverage: 0.5,
        patch_m: 0.2,
        color_rgb: [0.0, 0.0, 0.9],
    };
    let (image, _) = render(&down, &grown, &f, position, level(0.0), 0);
    let blue_on_pipe = (0..240)
        .filter(|&j| image[3 * (j * 320 + 160) + 2] > base[3 * (j * 320 + 160) + 2] + 60)
        .count();
    assert!(
        (40..=200).contains(&blue_on_pipe),
        "grown rows {blue_on_pipe} of 240"
    );
    assert_eq!(
        image[3 * (120 * 320 + 10)..][..3],
        base[3 * (120 * 320 + 10)..][..3]
    );
    // A plain surface renders exactly as before it existed.
    let (again, _) = render(&down, &Appearance::clean(), &f, position, level(0.0), 0);
    assert_eq!(again, base);
}

#[test]
fn vignetting_darkens_the_corners_by_its_fraction() {
    let down = CameraConfig {
        pitch_down_deg: 90.0,
        ..clean_config()
    };
    let f = field(vec![[100.0, 0.0], [120.0, 0.0]], 0.0);
    let position = Vector3::new(0.0, 0.0, -5.0);
    let (flat, _) = render(&down, &Appearance::clean(), &f, position, level(0.0), 0);
    let mut look = Appearance::clean();
    look.vignetting = 0.5;
    let (image, _) = render(&down, &look, &f, position, level(0.0), 0);
    let red = |im: &[u8], i: usize, j: usize| f64::from(im[3 * (j * 320 + i)]);
    // The seabed is uniform: the centre keeps its light, the corner pixel loses
    // about half (its centre is half a pixel in from the corner).
    assert!((red(&image, 160, 120) - red(&flat, 160, 120)).abs() <= 1.0);
    let ratio = red(&image, 0, 0) / red(&flat, 0, 0);
    assert!((ratio - 0.5).abs() < 0.03, "corner ratio {ratio}");
    let mid = red(&image, 80, 60) / red(&flat, 80, 60);
    assert!(mid > ratio && mid < 1.0, "between {mid}");
}

#[test]
fn ripples_stripe_the_seabed_across_their_direction() {
    let down = CameraConfig {
        pitch_down_deg: 90.0,
        ..clean_config()
    };
    let f = field(vec![[100.0, 0.0], [120.0, 0.0]], 0.0);
    let position = Vector3::new(0.0, 0.0, -5.0);
    let mut look = Appearance::clean();
    look.seabed.texture_contrast = 0.5;
    look.seabed.texture_octaves = 1;
    look.seabed.texture_scale_m = 0.5;
    look.seabed.ripple_wavelength_m = 0.5;
    look.seabed.ripple_strength = 4.0;
    // Crests run north-south (90 deg from east): the seabed varies along the
    // east axis, which is the image's vertical for a vehicle heading east.
    look.seabed.ripple_direction_deg = 90.0;
    let (image, _) = render(&down, &look, &f, position, level(0.0), 0);
    let red = |i: usize, j: usize| f64::from(image[3 * (j * 320 + i)]);
    let spread = |values: Vec<f64>| {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        values.iter().map(|v| (v - mean).abs()).sum::<f64>() / values.len() as f64
    };
    let down_column = spread((20..220).map(|j| red(160, j)).collect());
    let along_row = spread((60..260).map(|i| red(i, 120)).collect());
    assert!(
        down_column > 3.0 * along_row,
        "across the crests {down_column:.1}, along them {along_row:.1}"
    );
}

#[test]
fn the_camera_link_degrades_the_frame_after_the_sensor_and_keeps_the_pipe() {
    let config = CameraConfig::default();
    let f = straight();
    let position = Vector3::new(0.0, 1.0, -5.0);
    let (sharp, truth) = render(&config, &Appearance::default(), &f, position, level(0.0), 7);
    let look = Appearance {
        degradation: Degradation {
            resolution_scale: 0.4,
            chroma_subsampling: Chroma::Quarter,
            jpeg_quality: 30,
        },
        ..Appearance::default()
    };
    let (degraded, degraded_truth) = render(&config, &look, &f, position, level(0.0), 7);
    assert_eq!(truth, degraded_truth, "the truth is the geometry's");
    let diff = sharp
        .iter()
        .zip(&degraded)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    // The default look is soft (the water blurs it): still, over 1 % of the bytes move
    // by more than 8 levels.
    assert!(diff > sharp.len() / 100, "{diff} bytes differ");
    // Brightness along the true centre line still stands out from the seabed
    // beside it (the reward's extraction relies on that).
    let (on, off) = redness_on_and_off_the_pipe(&config, &degraded, &truth);
    assert!(on > off + 20.0, "pipe redness {on:.1} vs seabed {off:.1}");
    // A renderer switched to the degraded look renders its frames, and back.
    let mut r = Renderer::new(&config, &Appearance::default()).unwrap();
    let mut image = Vec::new();
    r.set_appearance(&look).unwrap();
    r.render(&f, position, level(0.0), 7, &mut image);
    assert_eq!(image, degraded);
    r.set_appearance(&Appearance::default()).unwrap();
    r.render(&f, position, level(0.0), 7, &mut image);
    assert_eq!(image, sharp);
}
