//! Sonar scan cost against world size: 5-beam scans in random maze-like worlds of 10,
//! 100 and 10,000 obstacles at constant density (100 per 60 m x 60 m), from poses in
//! free water, for pencil beams (1 ray) and the default 3-ray cone. The grid walk
//! should keep the cost flat in the obstacle count.

use auv_sensors::sonar::{Sonar, SonarConfig};
use auv_sim::geometry::{Obstacle, ObstacleIndex};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::f64::consts::{PI, TAU};
use std::hint::black_box;

/// Poses cycled through per benchmark (a power of two).
const POSES: usize = 4096;
/// Free water kept around each pose, m (about the hull's half length).
const POSE_CLEARANCE_M: f64 = 0.75;

/// A vehicle pose: x m, y m, ENU yaw rad.
type Pose = (f64, f64, f64);

/// A rock, a polygon (convex or star-shaped) or a pipe, sized like the maze generator's
/// but smaller, so 100 of them fill 60 m x 60 m like a maze.
fn random_obstacle(rng: &mut Pcg64Mcg, side_m: f64) -> Obstacle {
    let c = [rng.random_range(0.0..side_m), rng.random_range(0.0..side_m)];
    match rng.random_range(0..5) {
        0 | 1 => Obstacle::Circle {
            center_m: c,
            radius_m: rng.random_range(0.5..2.0),
        },
        2 | 3 => {
            let n = rng.random_range(5..11usize);
            let r = rng.random_range(0.8..3.0);
            let star = rng.random_bool(0.5);
            let points_m = (0..n)
                .map(|k| {
                    let a = TAU * (k as f64 + 0.4 * rng.random::<f64>()) / n as f64;
                    let rr = if star && k % 2 == 1 {
                        r * rng.random_range(0.4..0.8)
                    } else {
                        r
                    };
                    [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
                })
                .collect();
            Obstacle::Polygon { points_m }
        }
        _ => {
            let (len, a) = (rng.random_range(3.0..12.0), rng.random_range(0.0..TAU));
            Obstacle::Segment {
                a_m: c,
                b_m: [c[0] + len * a.cos(), c[1] + len * a.sin()],
            }
        }
    }
}

/// A world of `n` obstacles and poses in its free water; `None`
/// if the index refuses the obstacles or free water is too scarce (neither should
/// happen: the obstacles are valid by construction and cover a fraction of the area).
fn world(n: usize, seed: u64) -> Option<(ObstacleIndex, Vec<Pose>)> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let side_m = 60.0 * (n as f64 / 100.0).sqrt();
    let obstacles = (0..n).map(|_| random_obstacle(&mut rng, side_m)).collect();
    let index = ObstacleIndex::new(obstacles).ok()?;
    let mut poses = Vec::with_capacity(POSES);
    for _ in 0..1000 * POSES {
        if poses.len() == POSES {
            break;
        }
        let (x, y) = (rng.random_range(0.0..side_m), rng.random_range(0.0..side_m));
        if index.clearance([x, y], POSE_CLEARANCE_M) >= POSE_CLEARANCE_M {
            poses.push((x, y, rng.random_range(-PI..PI)));
        }
    }
    (poses.len() == POSES).then_some((index, poses))
}

fn scans(c: &mut Criterion) {
    let mut group = c.benchmark_group("sonar_scan");
    group.throughput(Throughput::Elements(1));
    for rays_per_beam in [1, 3] {
        let config = SonarConfig {
            rays_per_beam,
            ..SonarConfig::default()
        };
        let Ok(sonar) = Sonar::new(config) else {
            eprintln!("sonar config refused: no benchmark");
            return;
        };
        for n in [10, 100, 10_000] {
            let Some((index, poses)) = world(n, 1 + n as u64) else {
                eprintln!("world of {n} obstacles refused: skipped");
                continue;
            };
            let mut out = vec![0.0; sonar.beam_count()];
            let (mut sum_m, mut echoes) = (0.0, 0);
            for &(x, y, yaw) in &poses {
                sonar.scan(&index, x, y, yaw, &mut out);
                sum_m += out.iter().sum::<f64>();
                echoes += out.iter().filter(|&&r| r < 10.0).count();
            }
            let beams = (poses.len() * out.len()) as f64;
            eprintln!(
                "{n} obstacles, cell {:.2} m, grid {:?}: mean range {:.2} m, {:.0}% of beams echo",
                index.cell_m(),
                index.dims(),
                sum_m / beams,
                100.0 * echoes as f64 / beams
            );
            let id = BenchmarkId::new(format!("rays{rays_per_beam}"), n);
            group.bench_function(id, |b| {
                let mut k = 0;
                b.iter(|| {
                    let (x, y, yaw) = poses[k & (POSES - 1)];
                    k += 1;
                    sonar.scan(&index, x, y, yaw, &mut out);
                    black_box(&out);
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, scans);
criterion_main!(benches);
