//! Sonar tests: analytic ranges, grid walk against brute force, noise, config, YAML.

use super::cast::{Ray, Recent, obstacle_hit};
use super::*;
use auv_sim::geometry::{Obstacle, random_obstacles};
use rand::RngExt;
use std::f64::consts::{FRAC_PI_2, PI};

const TOL: f64 = 1e-9;

fn index(obstacles: Vec<Obstacle>) -> ObstacleIndex {
    ObstacleIndex::new(obstacles).unwrap()
}

/// One exact ray per beam, no cone, no offset.
fn pencil(angles: &[f64]) -> SonarConfig {
    SonarConfig {
        beam_angles_deg: angles.to_vec(),
        rays_per_beam: 1,
        beam_width_deg: 0.0,
        ..SonarConfig::default()
    }
}

fn scan(sonar: &Sonar, index: &ObstacleIndex, x: f64, y: f64, yaw: f64) -> Vec<f64> {
    let mut out = vec![-1.0; sonar.beam_count()];
    sonar.scan(index, x, y, yaw, &mut out);
    out
}

fn assert_close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() < TOL, "beam {k}: got {g}, want {w} ({got:?})");
    }
}

/// Nearest hit over every obstacle: what the grid walk must reproduce.
fn brute_cast(obstacles: &[Obstacle], ray: &Ray, max_m: f64) -> f64 {
    obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle_hit(&[*ray], o, &o.aabb(), i, f64::INFINITY, &mut Recent::new()))
        .fold(max_m, f64::min)
}

fn brute_scan(sonar: &Sonar, obstacles: &[Obstacle], x: f64, y: f64, yaw: f64) -> Vec<f64> {
    let (s, c) = yaw.sin_cos();
    let [mx, my] = sonar.mount_flu_m;
    let o = [x + c * mx - s * my, y + s * mx + c * my];
    let cfg = sonar.config();
    sonar
        .rays_flu
        .chunks_exact(cfg.rays_per_beam)
        .map(|rays| {
            rays.iter()
                .map(|&[dx, dy]| {
                    let ray = Ray::new(o, [c * dx - s * dy, s * dx + c * dy]);
                    brute_cast(obstacles, &ray, cfg.max_range_m)
                })
                .fold(cfg.max_range_m, f64::min)
                .max(cfg.min_range_m)
        })
        .collect()
}

#[test]
fn circle_ranges_with_mount_offset_and_yaw() {
    // Rock of radius 1 at (5, 0); the vehicle at the origin heading east.
    let world = index(vec![Obstacle::circle(5.0, 0.0, 1.0)]);
    let sonar = Sonar::new(pencil(&[0.0])).unwrap();
    assert_close(&scan(&sonar, &world, 0.0, 0.0, 0.0), &[4.0]);
    // Mounted 0.5 m forward: 0.5 m nearer.
    let fwd = Sonar::new(SonarConfig {
        position_m: [0.5, 0.0, 0.3],
        ..pencil(&[0.0])
    })
    .unwrap();
    assert_close(&scan(&fwd, &world, 0.0, 0.0, 0.0), &[3.5]);
    // Heading north, the rock 5 m east of the vehicle: it lies to starboard. A sensor
    // yawed 90 deg to starboard (FRD positive) looks straight at it; a port-yawed
    // one, or the 90 deg port beam of a forward one, looks away.
    let to_starboard = |yaw_deg, beam| {
        Sonar::new(SonarConfig {
            yaw_deg,
            ..pencil(&[beam])
        })
        .unwrap()
    };
    assert_close(
        &scan(&to_starboard(90.0, 0.0), &world, 0.0, 0.0, FRAC_PI_2),
        &[4.0],
    );
    assert_close(
        &scan(&to_starboard(-90.0, 0.0), &world, 0.0, 0.0, FRAC_PI_2),
        &[10.0],
    );
    assert_close(
        &scan(&to_starboard(0.0, -90.0), &world, 0.0, 0.0, FRAC_PI_2),
        &[4.0],
    );
    assert_close(
        &scan(&to_starboard(0.0, 90.0), &world, 0.0, 0.0, FRAC_PI_2),
        &[10.0],
    );
    // Mount 2 m to starboard (FRD +y) and yawed to starboard, vehicle heading north
    // from (0, 0): the sensor sits at (2, 0) and looks east, 2 m from the rock.
    let side = Sonar::new(SonarConfig {
        position_m: [0.0, 2.0, 0.0],
        yaw_deg: 90.0,
        ..pencil(&[0.0])
    })
    .unwrap();
    assert_close(&scan(&side, &world, 0.0, 0.0, FRAC_PI_2), &[2.0]);
    // An off-centre chord: a ray along y = 0.6 meets the circle at
    // x = 5 - sqrt(1 - 0.36) = 4.2.
    assert_close(&scan(&sonar, &world, 0.0, 0.6, 0.0), &[4.2]);
}

#[test]
fn five_beams_to_a_wall() {
    // A wall along x = 4 from y = -20 to 20; the vehicle at the origin heading east,
    // the sonar 1 m forward: beams at angle a read 3 / cos a.
    let world = index(vec![Obstacle::segment([4.0, -20.0], [4.0, 20.0])]);
    let sonar = Sonar::new(SonarConfig {
        position_m: [1.0, 0.0, 0.0],
        ..pencil(&[-60.0, -30.0, 0.0, 30.0, 60.0])
    })
    .unwrap();
    let want: Vec<f64> = [-60.0f64, -30.0, 0.0, 30.0, 60.0]
        .iter()
        .map(|a| 3.0 / a.to_radians().cos())
        .collect();
    assert_close(&scan(&sonar, &world, 0.0, 0.0, 0.0), &want);
    // Rotated world: the wall along y = 4, the vehicle heading north.
    let world = index(vec![Obstacle::segment([-20.0, 4.0], [20.0, 4.0])]);
    assert_close(&scan(&sonar, &world, 0.0, 0.0, FRAC_PI_2), &want);
    // Mount yawed 30 deg to starboard: beam a now reads 3 / cos(a - 30).
    let yawed = Sonar::new(SonarConfig {
        yaw_deg: 30.0,
        ..sonar.config().clone()
    })
    .unwrap();
    let want: Vec<f64> = [-60.0f64, -30.0, 0.0, 30.0, 60.0]
        .iter()
        .map(|a| {
            let c = (a - 30.0).to_radians().cos();
            if 3.0 / c <= 10.0 && c > 0.0 {
                3.0 / c
            } else {
                10.0
            }
        })
        .collect();
    assert_eq!(want[0], 10.0, "-90 deg runs parallel to the wall");
    assert_close(&scan(&yawed, &world, 0.0, 0.0, FRAC_PI_2), &want);
}

#[test]
fn segment_ends_and_collinear() {
    let sonar = Sonar::new(pencil(&[0.0])).unwrap();
    let world = index(vec![Obstacle::segment([3.0, -1.0], [3.0, 1.0])]);
    assert_close(&scan(&sonar, &world, 0.0, 1.0, 0.0), &[3.0]); // touches the end
    assert_close(&scan(&sonar, &world, 0.0, 1.0 + 1e-6, 0.0), &[10.0]);
    // A wall seen edge-on reads its nearer end.
    let world = index(vec![Obstacle::segment([6.0, 0.0], [2.5, 0.0])]);
    assert_close(&scan(&sonar, &world, 0.0, 0.0, 0.0), &[2.5]);
    // Heading away from it: nothing.
    assert_close(&scan(&sonar, &world, 0.0, 0.0, PI), &[10.0]);
}

/// A U shape opening up (+y); its notch is x in (1, 3), y in (1, 4).
fn u_shape() -> Obstacle {
    Obstacle::polygon(&[
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 4.0],
        [3.0, 4.0],
        [3.0, 1.0],
        [1.0, 1.0],
        [1.0, 4.0],
        [0.0, 4.0],
    ])
}

#[test]
fn convex_polygon() {
    // A diamond |x - 6| + |y| <= 1, clockwise winding.
    let world = index(vec![Obstacle::polygon(&[
        [5.0, 0.0],
        [6.0, 1.0],
        [7.0, 0.0],
        [6.0, -1.0],
    ])]);
    let sonar = Sonar::new(pencil(&[-45.0, 0.0, 45.0])).unwrap();
    // From the origin heading east: the west corner at 5; the 45 deg beams run along
    // y = +-x, which never comes within 1 (in |x - 6| + |y|) of the centre.
    assert_close(&scan(&sonar, &world, 0.0, 0.0, 0.0), &[10.0, 5.0, 10.0]);
    // From (4, -2) heading north-east: (4 + s/√2, -2 + s/√2) meets the south-west
    // edge x + y = 5 at (5.5, -0.5), s = 1.5 √2.
    let r = scan(&sonar, &world, 4.0, -2.0, PI / 4.0);
    assert!((r[1] - 1.5 * 2f64.sqrt()).abs() < TOL, "{r:?}");
    // Vehicle at (2, 0) heading north; the sensor 0.5 m forward, 1 m to starboard
    // (FRD) and yawed 90 deg to starboard: it sits at (3, 0.5) looking east, and
    // y = 0.5 meets the north-west edge y = x - 5 at x = 5.5. The +-45 deg beams run
    // parallel to the diamond's other edges and pass it.
    let mounted = Sonar::new(SonarConfig {
        position_m: [0.5, 1.0, 0.0],
        yaw_deg: 90.0,
        ..pencil(&[-45.0, 0.0, 45.0])
    })
    .unwrap();
    assert_close(
        &scan(&mounted, &world, 2.0, 0.0, FRAC_PI_2),
        &[10.0, 2.5, 10.0],
    );
}

#[test]
fn concave_polygon() {
    let world = index(vec![u_shape()]);
    let sonar = Sonar::new(pencil(&[0.0])).unwrap();
    // Heading down into the notch from above: the notch floor at y = 1.
    assert_close(&scan(&sonar, &world, 2.0, 8.0, -FRAC_PI_2), &[7.0]);
    // Across the top of an arm from the west at y = 3: hits the left arm at x = 0.
    assert_close(&scan(&sonar, &world, -2.0, 3.0, 0.0), &[2.0]);
    // Inside the notch looking east: the inner face of the right arm at x = 3.
    assert_close(&scan(&sonar, &world, 2.0, 3.0, 0.0), &[1.0]);
    // Starting inside the polygon (the base): 0, reported as min range.
    assert_close(&scan(&sonar, &world, 2.0, 0.5, 0.0), &[0.1]);
    assert_close(&scan(&sonar, &world, 0.5, 3.0, FRAC_PI_2), &[0.1]);
    // Through a vertex exactly: (0, 4) from (-3, 7) heading south-east.
    let r = scan(&sonar, &world, -3.0, 7.0, -PI / 4.0);
    assert!((r[0] - 3.0 * 2f64.sqrt()).abs() < TOL, "{r:?}");
    // Clockwise winding gives the same answers.
    let Obstacle::Polygon { mut points_m } = u_shape() else {
        unreachable!()
    };
    points_m.reverse();
    let cw = index(vec![Obstacle::Polygon { points_m }]);
    assert_close(&scan(&sonar, &cw, 2.0, 8.0, -FRAC_PI_2), &[7.0]);
    assert_close(&scan(&sonar, &cw, 2.0, 0.5, 0.0), &[0.1]);
}

#[test]
fn inside_a_circle_reads_min_range() {
    let world = index(vec![Obstacle::circle(0.0, 0.0, 2.0)]);
    let sonar = Sonar::new(SonarConfig::default()).unwrap();
    assert_close(&scan(&sonar, &world, 0.3, 0.2, 1.0), &[0.1; 5]);
}

#[test]
fn beyond_range_and_empty_world() {
    let world = index(vec![Obstacle::circle(20.0, 0.0, 1.0)]);
    let sonar = Sonar::new(SonarConfig::default()).unwrap();
    assert_close(&scan(&sonar, &world, 0.0, 0.0, 0.0), &[10.0; 5]);
    // Just inside max range: 9.5 m to the rock surface.
    let near = index(vec![Obstacle::circle(10.5, 0.0, 1.0)]);
    let r = scan(&sonar, &near, 0.0, 0.0, 0.0);
    assert!(
        (r[2] - 9.5).abs() < TOL && r[0] == 10.0 && r[4] == 10.0,
        "{r:?}"
    );
    let empty = index(vec![]);
    assert_close(&scan(&sonar, &empty, 3.0, -7.0, 0.4), &[10.0; 5]);
    // A longer output keeps its tail; a shorter one gets the first beams.
    let mut long = [-1.0; 7];
    sonar.scan(&empty, 0.0, 0.0, 0.0, &mut long);
    assert_eq!(long, [10.0, 10.0, 10.0, 10.0, 10.0, -1.0, -1.0]);
    let mut short = [-1.0; 2];
    sonar.scan(&empty, 0.0, 0.0, 0.0, &mut short);
    assert_eq!(short, [10.0, 10.0]);
    // A non-finite pose is an erroneous reading.
    assert!(
        scan(&sonar, &world, f64::NAN, 0.0, 0.0)
            .iter()
            .all(|r| r.is_nan())
    );
    assert!(
        scan(&sonar, &world, 0.0, 0.0, f64::INFINITY)
            .iter()
            .all(|r| r.is_nan())
    );
}

#[test]
fn ray_starting_outside_the_grid() {
    // Grid spans only the obstacles; the sensor sits well outside it.
    let world = index(vec![
        Obstacle::circle(5.0, 5.0, 1.0),
        Obstacle::segment([8.0, 2.0], [8.0, 8.0]),
    ]);
    let b = world.bounds();
    assert!(!b.contains([0.0, 5.0]));
    let sonar = Sonar::new(pencil(&[-10.0, 0.0, 10.0])).unwrap();
    let r = scan(&sonar, &world, 0.0, 5.0, 0.0);
    assert!((r[1] - 4.0).abs() < TOL, "{r:?}");
    let obstacles = world.obstacles().to_vec();
    assert_close(&r, &brute_scan(&sonar, &obstacles, 0.0, 5.0, 0.0));
    // Along the grid's edge from outside, and aimed past it.
    assert_close(
        &scan(&sonar, &world, -3.0, 8.0, 0.0),
        &brute_scan(&sonar, &obstacles, -3.0, 8.0, 0.0),
    );
    assert_close(&scan(&sonar, &world, 0.0, -5.0, PI), &[10.0; 3]);
    // From behind the wall, heading west through it towards the rock.
    let r = scan(&sonar, &world, 12.0, 5.0, PI);
    assert!((r[1] - 4.0).abs() < TOL, "{r:?}");
}

#[test]
fn beam_cone_takes_the_nearest_ray() {
    // A small rock just off the beam axis: only the cone's edge ray sees it.
    // 3 deg cone, 3 rays at -1.5, 0, +1.5 deg. Rock centred 5 m out, 1.5 deg to port.
    let a = 1.5f64.to_radians();
    let world = index(vec![Obstacle::circle(5.0 * a.cos(), 5.0 * a.sin(), 0.05)]);
    let pencil1 = Sonar::new(pencil(&[0.0])).unwrap();
    assert_close(&scan(&pencil1, &world, 0.0, 0.0, 0.0), &[10.0]);
    let cone = Sonar::new(SonarConfig {
        beam_width_deg: 3.0,
        rays_per_beam: 3,
        ..pencil(&[0.0])
    })
    .unwrap();
    assert_close(&scan(&cone, &world, 0.0, 0.0, 0.0), &[4.95]);
    // Two walls: the centre ray would see the far one, the edge ray the near one.
    let world = index(vec![
        Obstacle::segment([8.0, -1.0], [8.0, 1.0]),
        Obstacle::segment([6.0, 0.05], [6.0, 1.0]),
    ]);
    assert_close(&scan(&pencil1, &world, 0.0, 0.0, 0.0), &[8.0]);
    assert_close(&scan(&cone, &world, 0.0, 0.0, 0.0), &[6.0 / a.cos()]);
}

#[test]
fn grid_walk_matches_brute_force() {
    let mut rng = Pcg64Mcg::seed_from_u64(17);
    let obstacles = random_obstacles(&mut rng, 2000, 400.0);
    let long = SonarConfig {
        max_range_m: 25.0,
        ..SonarConfig::default()
    };
    let sonars = [
        // The default cone, mounted off-centre and yawed.
        SonarConfig {
            position_m: [0.7, -0.3, 0.2],
            yaw_deg: 12.0,
            ..long.clone()
        },
        // Five rays a beam (groups of 3 and 2); at yaw 0 the centre ray of the middle
        // beam runs exactly along +x, so its y direction is exactly 0.
        SonarConfig {
            beam_angles_deg: vec![-40.0, -20.0, 0.0, 20.0, 40.0],
            beam_width_deg: 6.0,
            rays_per_beam: 5,
            ..long.clone()
        },
        // Pencil beams.
        SonarConfig {
            position_m: [-0.4, 0.5, 0.0],
            rays_per_beam: 1,
            ..long.clone()
        },
    ];
    for (config, poses) in sonars.into_iter().zip([5000, 1500, 1500]) {
        let sonar = Sonar::new(config).unwrap();
        for world in [
            ObstacleIndex::new(obstacles.clone()).unwrap(),
            ObstacleIndex::with_cell_size(obstacles.clone(), 2.5).unwrap(),
        ] {
            let (mut hits, mut inside) = (0, 0);
            let mut out = [0.0; 5];
            for k in 0..poses {
                // Some poses outside the grid, some on exact cell corners and axes.
                let (x, y, yaw) = if k % 50 == 0 {
                    let o = world.origin_m();
                    let cell = world.cell_m();
                    let (kx, ky) = (rng.random_range(0..40), rng.random_range(0..40));
                    let quarter = rng.random_range(0..4);
                    (
                        o[0] + cell * f64::from(kx),
                        o[1] + cell * f64::from(ky),
                        FRAC_PI_2 * f64::from(quarter),
                    )
                } else {
                    (
                        rng.random_range(-40.0..440.0),
                        rng.random_range(-40.0..440.0),
                        rng.random_range(-PI..PI),
                    )
                };
                sonar.scan(&world, x, y, yaw, &mut out);
                let want = brute_scan(&sonar, &obstacles, x, y, yaw);
                for (g, w) in out.iter().zip(&want) {
                    assert!(
                        (g - w).abs() <= 1e-9,
                        "at ({x}, {y}, {yaw}): {out:?} vs {want:?}"
                    );
                }
                hits += out.iter().filter(|&&r| r < 25.0).count();
                inside += out.iter().filter(|&&r| r == 0.1).count();
            }
            let beams = 5 * poses;
            assert!(
                hits > beams / 5 && hits < beams * 4 / 5,
                "mix hits and misses: {hits} of {beams}"
            );
            assert!(inside > 0, "some poses start inside an obstacle");
        }
    }
}

#[test]
fn noise_statistics() {
    let sonar = Sonar::new(SonarConfig {
        range_noise_std_m: 0.2,
        ..SonarConfig::default()
    })
    .unwrap();
    let n = 20_000;
    let mut ranges = vec![5.0; n];
    let mut noise = sonar.noise(42);
    noise.apply(&mut ranges);
    let mean = ranges.iter().sum::<f64>() / n as f64;
    let var = ranges.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    // Standard errors of the mean and of the standard deviation estimates.
    let se_mean = 0.2 / (n as f64).sqrt();
    let se_std = 0.2 / (2.0 * (n - 1) as f64).sqrt();
    assert!((mean - 5.0).abs() < 3.0 * se_mean, "mean {mean}");
    assert!((std - 0.2).abs() < 3.0 * se_std, "std {std}");
    // Same seed, same noise; another seed, other noise.
    let mut again = vec![5.0; n];
    sonar.noise(42).apply(&mut again);
    assert_eq!(again, ranges);
    let mut other = vec![5.0; n];
    sonar.noise(43).apply(&mut other);
    assert_ne!(other, ranges);

    // Clamping into the limits, NaN passes through.
    let mut edge = vec![0.1, 10.0, f64::NAN];
    let mut wild = SonarNoise::new(
        &SonarConfig {
            range_noise_std_m: 50.0,
            ..SonarConfig::default()
        },
        1,
    )
    .unwrap();
    for _ in 0..100 {
        wild.apply(&mut edge);
        assert!((0.1..=10.0).contains(&edge[0]) && (0.1..=10.0).contains(&edge[1]));
        assert!(edge[2].is_nan());
    }

    let p = 0.1;
    let mut drop = sonar_with_dropout(p).noise(7);
    let mut ranges = vec![3.0; n];
    drop.apply(&mut ranges);
    let dropped = ranges.iter().filter(|&&r| r == 10.0).count() as f64 / n as f64;
    let se = (p * (1.0 - p) / n as f64).sqrt();
    assert!((dropped - p).abs() < 3.0 * se, "dropout rate {dropped}");
    assert!(ranges.iter().all(|&r| r == 3.0 || r == 10.0));
    let mut erroneous = [f64::NAN];
    sonar_with_dropout(1.0).noise(3).apply(&mut erroneous);
    assert!(erroneous[0].is_nan(), "a NaN reading never becomes a range");
}

fn sonar_with_dropout(p: f64) -> Sonar {
    Sonar::new(SonarConfig {
        dropout_probability: p,
        ..SonarConfig::default()
    })
    .unwrap()
}

#[test]
fn config_errors_name_the_field() {
    let bad = |c: SonarConfig| c.validate().unwrap_err();
    let d = SonarConfig::default;
    let e = bad(SonarConfig {
        beam_angles_deg: vec![-60.0, -30.0, 0.0, 40.0],
        ..d()
    });
    assert!(matches!(e, SonarError::UnevenBeams { index: 2, .. }), "{e}");
    assert_eq!(e.field(), "beam_angles_deg");
    assert!(e.to_string().contains("beam_angles_deg"), "{e}");
    let e = bad(SonarConfig {
        beam_angles_deg: vec![30.0, 0.0, -30.0],
        ..d()
    });
    assert!(
        matches!(e, SonarError::BeamsNotIncreasing { index: 1, .. }),
        "{e}"
    );
    assert_eq!(
        bad(SonarConfig {
            beam_angles_deg: vec![],
            ..d()
        }),
        SonarError::BeamCount(0)
    );
    let e = bad(SonarConfig {
        min_range_m: 10.0,
        max_range_m: 10.0,
        ..d()
    });
    assert!(matches!(e, SonarError::RangeOrder { .. }), "{e}");
    assert!(e.to_string().contains("min_range_m") && e.to_string().contains("max_range_m"));
    let e = bad(SonarConfig {
        rays_per_beam: 4,
        ..d()
    });
    assert_eq!(e, SonarError::RaysPerBeam(4));
    assert!(e.to_string().contains("rays_per_beam"), "{e}");
    assert_eq!(
        bad(SonarConfig {
            rays_per_beam: 0,
            ..d()
        }),
        SonarError::RaysPerBeam(0)
    );
    for (field, cfg) in [
        (
            "max_range_m",
            SonarConfig {
                max_range_m: f64::NAN,
                ..d()
            },
        ),
        (
            "min_range_m",
            SonarConfig {
                min_range_m: f64::NAN,
                ..d()
            },
        ),
        (
            "yaw_deg",
            SonarConfig {
                yaw_deg: f64::NAN,
                ..d()
            },
        ),
        (
            "position_m",
            SonarConfig {
                position_m: [0.0, f64::INFINITY, 0.0],
                ..d()
            },
        ),
        (
            "beam_angles_deg",
            SonarConfig {
                beam_angles_deg: vec![0.0, f64::NAN],
                ..d()
            },
        ),
        (
            "range_noise_std_m",
            SonarConfig {
                range_noise_std_m: f64::NAN,
                ..d()
            },
        ),
        (
            "rate_hz",
            SonarConfig {
                rate_hz: f64::NAN,
                ..d()
            },
        ),
    ] {
        let e = bad(cfg);
        assert!(matches!(e, SonarError::NonFinite { .. }), "{field}: {e}");
        assert_eq!(e.field(), field);
        assert!(e.to_string().contains(field), "{e}");
    }
    for (field, cfg) in [
        (
            "min_range_m",
            SonarConfig {
                min_range_m: -1.0,
                ..d()
            },
        ),
        (
            "beam_width_deg",
            SonarConfig {
                beam_width_deg: -1.0,
                ..d()
            },
        ),
        (
            "range_noise_std_m",
            SonarConfig {
                range_noise_std_m: -0.1,
                ..d()
            },
        ),
        (
            "dropout_probability",
            SonarConfig {
                dropout_probability: 1.5,
                ..d()
            },
        ),
        (
            "rate_hz",
            SonarConfig {
                rate_hz: 0.0,
                ..d()
            },
        ),
        (
            "beam_angles_deg",
            SonarConfig {
                beam_angles_deg: vec![0.0, 190.0],
                ..d()
            },
        ),
    ] {
        let e = bad(cfg);
        assert!(matches!(e, SonarError::OutOfRange { .. }), "{field}: {e}");
        assert_eq!(e.field(), field);
    }
    assert!(
        Sonar::new(SonarConfig {
            rays_per_beam: 2,
            ..d()
        })
        .is_err()
    );
    assert!(
        SonarNoise::new(
            &SonarConfig {
                dropout_probability: -0.1,
                ..d()
            },
            0
        )
        .is_err()
    );
    // One beam is a valid (if dull) scan.
    assert!(
        SonarConfig {
            beam_angles_deg: vec![0.0],
            ..d()
        }
        .validate()
        .is_ok()
    );
    // 1/3 deg steps written out to 9 decimals still count as even.
    let thirds = vec![-0.333333333, 0.0, 0.333333333, 0.666666667];
    assert!(
        SonarConfig {
            beam_angles_deg: thirds,
            ..d()
        }
        .validate()
        .is_ok()
    );
}

#[test]
fn yaml_round_trip() {
    let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(
        "position_m: [0.6, 0.0, 0.1]\n\
         yaw_deg: -5\n\
         beam_angles_deg: [-45, -22.5, 0, 22.5, 45]\n\
         max_range_m: 20\n\
         range_noise_std_m: 0.05\n",
    )
    .unwrap();
    let c = SonarConfig::from_yaml(&value).unwrap();
    assert_eq!(c.position_m, [0.6, 0.0, 0.1]);
    assert_eq!(c.yaw_deg, -5.0);
    assert_eq!(c.beam_angles_deg, vec![-45.0, -22.5, 0.0, 22.5, 45.0]);
    assert_eq!(c.max_range_m, 20.0);
    assert_eq!(c.min_range_m, 0.1, "omitted fields take defaults");
    assert_eq!(c.rays_per_beam, 3);
    let back = serde_yaml_ng::to_value(&c).unwrap();
    assert_eq!(SonarConfig::from_yaml(&back).unwrap(), c);
    let text = serde_yaml_ng::to_string(&SonarConfig::default()).unwrap();
    let parsed: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).unwrap();
    assert_eq!(
        SonarConfig::from_yaml(&parsed).unwrap(),
        SonarConfig::default()
    );
    assert_eq!(
        SonarConfig::from_yaml(&serde_yaml_ng::Value::Null).unwrap(),
        SonarConfig::default()
    );

    // Unknown fields and invalid values are refused with the field named.
    let unknown: serde_yaml_ng::Value = serde_yaml_ng::from_str("max_rnage_m: 5").unwrap();
    let e = SonarConfig::from_yaml(&unknown).unwrap_err();
    assert!(
        matches!(e, SonarError::Yaml(_)) && e.to_string().contains("max_rnage_m"),
        "{e}"
    );
    let uneven: serde_yaml_ng::Value =
        serde_yaml_ng::from_str("beam_angles_deg: [-60, -20, 0, 30, 60]").unwrap();
    let e = SonarConfig::from_yaml(&uneven).unwrap_err();
    assert_eq!(e.field(), "beam_angles_deg");
    let wrong_type: serde_yaml_ng::Value = serde_yaml_ng::from_str("rays_per_beam: -1").unwrap();
    assert!(SonarConfig::from_yaml(&wrong_type).is_err());
}

#[test]
fn laser_scan_message() {
    let sonar = Sonar::new(SonarConfig::default()).unwrap();
    let stamp = Time {
        sec: 12,
        nanosec: 500,
    };
    let msg = sonar.laser_scan(&[1.0, 2.5, 10.0, 0.1, 3.25], stamp, "girona500/sonar");
    assert_eq!(msg.header.stamp, stamp);
    assert_eq!(msg.header.frame_id, "girona500/sonar");
    assert_eq!(msg.angle_min, (-60f64).to_radians() as f32);
    assert_eq!(msg.angle_max, 60f64.to_radians() as f32);
    assert_eq!(msg.angle_increment, 30f64.to_radians() as f32);
    let last = msg.angle_min + 4.0 * msg.angle_increment;
    assert!((last - msg.angle_max).abs() < 1e-6);
    assert_eq!(msg.scan_time, 0.1);
    assert_eq!(msg.time_increment, 0.0);
    assert_eq!((msg.range_min, msg.range_max), (0.1, 10.0));
    assert_eq!(msg.ranges, vec![1.0, 2.5, 10.0, 0.1, 3.25]);
    assert!(msg.intensities.is_empty());
    let one = Sonar::new(pencil(&[15.0])).unwrap();
    let msg = one.laser_scan(&[4.0], stamp, "s");
    assert_eq!(
        (msg.angle_min, msg.angle_max, msg.angle_increment),
        (msg.angle_min, msg.angle_min, 0.0)
    );
}
