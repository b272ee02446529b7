//! Seeded procedural obstacle-avoidance mazes: rocks (circles, convex or star-shaped
//! polygons) and pipes (segments) around a start and a sequence of waypoints. Every maze
//! returned has been checked on an occupancy grid to hold a collision-free route.

use crate::geometry::{Obstacle, distance};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// Draws per waypoint or obstacle before that one is given up.
const PLACE_TRIES: usize = 100;
/// Largest occupancy grid the path check may build (cells).
const MAX_GRID_CELLS: f64 = 4e6;
/// Angular jitter of polygon vertices, as a fraction of their even spacing. Below 0.5
/// every gap stays under half a turn even for triangles, so polygons contain their centre.
const VERTEX_JITTER: f64 = 0.4;
/// Star-shaped rocks pull vertices in to at least this fraction of their radius.
const STAR_INNER: f64 = 0.4;

/// Generator settings; every field may be omitted in YAML and then takes its default.
/// The area runs from (0, 0) to (`width_m`, `height_m`) in world x-y (ENU).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MazeGenConfig {
    /// East extent of the area. Default 100.
    pub width_m: f64,
    /// North extent of the area. Default 100.
    pub height_m: f64,
    /// [min, max] number of random obstacles, walls and blockers not included. Default [25, 45].
    pub obstacle_count_range: [usize; 2],
    /// Relative weight of circles among random obstacles. Default 0.4.
    pub circle_fraction: f64,
    /// Relative weight of polygon rocks. Default 0.4.
    pub polygon_fraction: f64,
    /// Relative weight of pipes (segments). Default 0.2.
    pub segment_fraction: f64,
    /// [min, max] circle radius. Default [1, 3].
    pub circle_radius_range_m: [f64; 2],
    /// [min, max] polygon circumradius. Default [1.5, 5].
    pub polygon_radius_range_m: [f64; 2],
    /// [min, max] polygon vertex count, at least 3. Default [5, 10].
    pub polygon_vertex_count_range: [usize; 2],
    /// Share of polygons that are star-shaped (concave) rather than convex. Default 0.5.
    pub star_fraction: f64,
    /// [min, max] pipe length. Default [5, 25].
    pub segment_length_range_m: [f64; 2],
    /// Four wall segments along the area's edges. Default true.
    pub boundary_walls: bool,
    /// Number of waypoints after the start, at least 1. Default 3.
    pub waypoint_count: usize,
    /// Least distance from the start to waypoint 0 and between consecutive waypoints. Default 30.
    pub waypoint_spacing_min_m: f64,
    /// Obstacles centred on each straight leg, so the direct line is never free. Default 1.
    pub blockers_per_leg: usize,
    /// Free distance kept around the start and every waypoint (walls included). Default 5.
    pub clearance_m: f64,
    /// Radius of the vehicle for the path check. Default 1.
    pub vehicle_radius_m: f64,
    /// Cell size of the path-check occupancy grid. Default 0.5.
    pub path_cell_m: f64,
    /// Start heading is the bearing to waypoint 0 plus a uniform error up to this. Default 0.35.
    pub start_heading_jitter_rad: f64,
    /// Mazes drawn before giving up when none has a route. Default 50.
    pub max_attempts: u32,
}

impl Default for MazeGenConfig {
    fn default() -> Self {
        MazeGenConfig {
            width_m: 100.0,
            height_m: 100.0,
            obstacle_count_range: [25, 45],
            circle_fraction: 0.4,
            polygon_fraction: 0.4,
            segment_fraction: 0.2,
            circle_radius_range_m: [1.0, 3.0],
            polygon_radius_range_m: [1.5, 5.0],
            polygon_vertex_count_range: [5, 10],
            star_fraction: 0.5,
            segment_length_range_m: [5.0, 25.0],
            boundary_walls: true,
            waypoint_count: 3,
            waypoint_spacing_min_m: 30.0,
            blockers_per_leg: 1,
            clearance_m: 5.0,
            vehicle_radius_m: 1.0,
            path_cell_m: 0.5,
            start_heading_jitter_rad: 0.35,
            max_attempts: 50,
        }
    }
}

/// Why no maze was produced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MazeError {
    #[error("invalid maze config: {field}: {reason}")]
    InvalidConfig { field: &'static str, reason: String },
    #[error("no usable maze in {attempts} attempts; last attempt: {last}")]
    Exhausted { attempts: u32, last: AttemptFailure },
}

/// Why one attempt was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum AttemptFailure {
    #[error("waypoint {0} could not be placed waypoint_spacing_min_m from the previous point")]
    WaypointPlacement(usize),
    #[error("waypoint {0} is not reachable from the start without collision")]
    NoPath(usize),
}

fn invalid(field: &'static str, reason: impl Into<String>) -> MazeError {
    MazeError::InvalidConfig {
        field,
        reason: reason.into(),
    }
}

fn positive(field: &'static str, x: f64) -> Result<(), MazeError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {x}"),
        ))
    }
}

fn range_m(field: &'static str, [lo, hi]: [f64; 2]) -> Result<(), MazeError> {
    positive(field, lo)?;
    positive(field, hi)?;
    if lo > hi {
        return Err(invalid(field, format!("min {lo} exceeds max {hi}")));
    }
    Ok(())
}

impl MazeGenConfig {
    /// Checks every setting, so generation can only fail by not finding a route.
    pub fn validate(&self) -> Result<(), MazeError> {
        positive("width_m", self.width_m)?;
        positive("height_m", self.height_m)?;
        let [lo, hi] = self.obstacle_count_range;
        if lo > hi || hi > 100_000 {
            return Err(invalid(
                "obstacle_count_range",
                format!("need min <= max <= 100000, got [{lo}, {hi}]"),
            ));
        }
        let fractions = [
            self.circle_fraction,
            self.polygon_fraction,
            self.segment_fraction,
        ];
        if fractions.iter().any(|f| !(f.is_finite() && *f >= 0.0))
            || fractions.iter().sum::<f64>() <= 0.0
        {
            return Err(invalid(
                "circle_fraction/polygon_fraction/segment_fraction",
                format!("need finite, non-negative weights with a positive sum, got {fractions:?}"),
            ));
        }
        range_m("circle_radius_range_m", self.circle_radius_range_m)?;
        range_m("polygon_radius_range_m", self.polygon_radius_range_m)?;
        let [lo, hi] = self.polygon_vertex_count_range;
        if lo < 3 || lo > hi || hi > 64 {
            return Err(invalid(
                "polygon_vertex_count_range",
                format!("need 3 <= min <= max <= 64, got [{lo}, {hi}]"),
            ));
        }
        if !(0.0..=1.0).contains(&self.star_fraction) {
            return Err(invalid(
                "star_fraction",
                format!("must be in [0, 1], got {}", self.star_fraction),
            ));
        }
        range_m("segment_length_range_m", self.segment_length_range_m)?;
        if !(1..=1000).contains(&self.waypoint_count) {
            return Err(invalid(
                "waypoint_count",
                format!("must be in 1..=1000, got {}", self.waypoint_count),
            ));
        }
        if self.blockers_per_leg > 100 {
            return Err(invalid(
                "blockers_per_leg",
                format!("at most 100, got {}", self.blockers_per_leg),
            ));
        }
        positive("vehicle_radius_m", self.vehicle_radius_m)?;
        positive("path_cell_m", self.path_cell_m)?;
        positive("clearance_m", self.clearance_m)?;
        // The cells holding the start and waypoints must pass the path check's test.
        let least = self.vehicle_radius_m + 2.0 * self.path_cell_m;
        if self.clearance_m < least {
            return Err(invalid(
                "clearance_m",
                format!(
                    "must be at least vehicle_radius_m + 2 * path_cell_m = {least}, got {}",
                    self.clearance_m
                ),
            ));
        }
        if (self.width_m / self.path_cell_m) * (self.height_m / self.path_cell_m) > MAX_GRID_CELLS {
            return Err(invalid(
                "path_cell_m",
                format!("grid over the area would exceed {MAX_GRID_CELLS} cells"),
            ));
        }
        // Any point of the inner area has a free spot this far away, with room to spare.
        let inner =
            (self.width_m - 2.0 * self.clearance_m).min(self.height_m - 2.0 * self.clearance_m);
        if inner <= 0.0 {
            return Err(invalid(
                "width_m/height_m",
                format!(
                    "area must exceed 2 * clearance_m = {}",
                    2.0 * self.clearance_m
                ),
            ));
        }
        let spacing = self.waypoint_spacing_min_m;
        if !(spacing.is_finite() && spacing >= 0.0 && spacing <= inner / 2.0) {
            return Err(invalid(
                "waypoint_spacing_min_m",
                format!(
                    "must be in [0, {}] (half the area's short side less 2 * clearance_m), got {spacing}",
                    inner / 2.0
                ),
            ));
        }
        if !(self.start_heading_jitter_rad.is_finite() && self.start_heading_jitter_rad >= 0.0) {
            return Err(invalid(
                "start_heading_jitter_rad",
                "must be finite and non-negative",
            ));
        }
        if self.max_attempts == 0 {
            return Err(invalid("max_attempts", "must be at least 1"));
        }
        Ok(())
    }
}

/// One generated task: reach `waypoints` in order from `start_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Maze {
    /// Walls (if enabled) first, then per-leg blockers, then the random obstacles.
    pub obstacles: Vec<Obstacle>,
    pub waypoints: Vec<[f64; 2]>,
    pub start_m: [f64; 2],
    /// Roughly the bearing to the first waypoint (ENU yaw).
    pub start_heading_rad: f64,
}

/// Generates a maze; the same config and seed always give the same maze. Attempts whose
/// route is blocked are redrawn from the same seeded stream, up to `max_attempts`.
pub fn generate(cfg: &MazeGenConfig, seed: u64) -> Result<Maze, MazeError> {
    cfg.validate()?;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut attempts = 1;
    loop {
        match attempt(cfg, &mut rng) {
            Ok(maze) => return Ok(maze),
            Err(last) if attempts >= cfg.max_attempts => {
                return Err(MazeError::Exhausted { attempts, last });
            }
            Err(_) => attempts += 1,
        }
    }
}

fn attempt(cfg: &MazeGenConfig, rng: &mut Pcg64Mcg) -> Result<Maze, AttemptFailure> {
    let c = cfg.clearance_m;
    let inner = |rng: &mut Pcg64Mcg| {
        [
            uniform(rng, [c, cfg.width_m - c]),
            uniform(rng, [c, cfg.height_m - c]),
        ]
    };
    let start_m = inner(rng);
    let mut waypoints = Vec::with_capacity(cfg.waypoint_count);
    let mut prev = start_m;
    for k in 0..cfg.waypoint_count {
        prev = (0..PLACE_TRIES)
            .map(|_| inner(rng))
            .find(|p| dist(*p, prev) >= cfg.waypoint_spacing_min_m)
            .ok_or(AttemptFailure::WaypointPlacement(k))?;
        waypoints.push(prev);
    }

    let route: Vec<[f64; 2]> = std::iter::once(start_m)
        .chain(waypoints.iter().copied())
        .collect();
    let mut obstacles = if cfg.boundary_walls {
        walls(cfg)
    } else {
        Vec::new()
    };
    for leg in route.windows(2) {
        for _ in 0..cfg.blockers_per_leg {
            let on_leg = |rng: &mut Pcg64Mcg| lerp(leg[0], leg[1], uniform(rng, [0.3, 0.7]));
            obstacles.extend(place(cfg, rng, &route, on_leg));
        }
    }
    for _ in 0..uniform_count(rng, cfg.obstacle_count_range) {
        let anywhere = |rng: &mut Pcg64Mcg| {
            [
                uniform(rng, [0.0, cfg.width_m]),
                uniform(rng, [0.0, cfg.height_m]),
            ]
        };
        obstacles.extend(place(cfg, rng, &route, anywhere));
    }

    // Blocking cells closer than radius + half a cell guarantees the straight moves
    // between free cell centres keep the full vehicle radius.
    let mut grid = Occupancy::new(cfg.width_m, cfg.height_m, cfg.path_cell_m);
    grid.rasterize(&obstacles, cfg.vehicle_radius_m + cfg.path_cell_m / 2.0);
    let reached = grid.reachable(start_m);
    if let Some(k) = waypoints
        .iter()
        .position(|w| !reached.get(grid.cell_of(*w)).copied().unwrap_or(false))
    {
        return Err(AttemptFailure::NoPath(k));
    }

    let to_first = waypoints
        .first()
        .map_or([1.0, 0.0], |w| [w[0] - start_m[0], w[1] - start_m[1]]);
    let jitter = cfg.start_heading_jitter_rad;
    let heading = to_first[1].atan2(to_first[0]) + uniform(rng, [-jitter, jitter]);
    Ok(Maze {
        obstacles,
        waypoints,
        start_m,
        start_heading_rad: (heading + PI).rem_euclid(TAU) - PI,
    })
}

/// Draws obstacles centred by `centre` until one keeps `clearance_m` from every route point.
fn place(
    cfg: &MazeGenConfig,
    rng: &mut Pcg64Mcg,
    route: &[[f64; 2]],
    mut centre: impl FnMut(&mut Pcg64Mcg) -> [f64; 2],
) -> Option<Obstacle> {
    (0..PLACE_TRIES).find_map(|_| {
        let c = centre(rng);
        let o = random_shape(cfg, rng, c);
        let clear = route.iter().all(|p| distance(&o, *p) >= cfg.clearance_m);
        (clear && o.validate().is_ok()).then_some(o)
    })
}

/// A random obstacle containing the point `c`.
fn random_shape(cfg: &MazeGenConfig, rng: &mut Pcg64Mcg, c: [f64; 2]) -> Obstacle {
    let total = cfg.circle_fraction + cfg.polygon_fraction + cfg.segment_fraction;
    let pick = rng.random::<f64>() * total;
    if pick < cfg.circle_fraction {
        Obstacle::Circle {
            center_m: c,
            radius_m: uniform(rng, cfg.circle_radius_range_m),
        }
    } else if pick < cfg.circle_fraction + cfg.polygon_fraction {
        let n = uniform_count(rng, cfg.polygon_vertex_count_range);
        let r = uniform(rng, cfg.polygon_radius_range_m);
        let star = rng.random::<f64>() < cfg.star_fraction;
        let phase = uniform(rng, [0.0, TAU]);
        // Vertices in angular order: on a circle they are convex; with varied radii, star-shaped.
        let points_m = (0..n)
            .map(|k| {
                let a = phase + TAU * (k as f64 + VERTEX_JITTER * rng.random::<f64>()) / n as f64;
                let rr = if star {
                    r * uniform(rng, [STAR_INNER, 1.0])
                } else {
                    r
                };
                [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
            })
            .collect();
        Obstacle::Polygon { points_m }
    } else {
        let half = uniform(rng, cfg.segment_length_range_m) / 2.0;
        let (s, co) = uniform(rng, [0.0, PI]).sin_cos();
        Obstacle::Segment {
            a_m: [c[0] - half * co, c[1] - half * s],
            b_m: [c[0] + half * co, c[1] + half * s],
        }
    }
}

fn walls(cfg: &MazeGenConfig) -> Vec<Obstacle> {
    let (w, h) = (cfg.width_m, cfg.height_m);
    let corners = [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]];
    (0..4)
        .map(|k| Obstacle::Segment {
            a_m: corners[k],
            b_m: corners[(k + 1) % 4],
        })
        .collect()
}

/// Uniform in [lo, hi]; lo when the range is empty. Unlike `random_range` it cannot panic.
fn uniform(rng: &mut Pcg64Mcg, [lo, hi]: [f64; 2]) -> f64 {
    lo + (hi - lo).max(0.0) * rng.random::<f64>()
}

/// Uniform integer in [lo, hi]; lo when the range is empty.
fn uniform_count(rng: &mut Pcg64Mcg, [lo, hi]: [usize; 2]) -> usize {
    let span = hi.saturating_sub(lo);
    lo + ((rng.random::<f64>() * (span as f64 + 1.0)) as usize).min(span)
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A grid of cells over the area; a cell is blocked when its centre is too close to an obstacle.
struct Occupancy {
    cell_m: f64,
    nx: usize,
    ny: usize,
    blocked: Vec<bool>,
}

impl Occupancy {
    fn new(width_m: f64, height_m: f64, cell_m: f64) -> Self {
        let nx = (width_m / cell_m).ceil().max(1.0) as usize;
        let ny = (height_m / cell_m).ceil().max(1.0) as usize;
        Occupancy {
            cell_m,
            nx,
            ny,
            blocked: vec![false; nx * ny],
        }
    }

    fn centre(&self, ix: usize, iy: usize) -> [f64; 2] {
        [
            (ix as f64 + 0.5) * self.cell_m,
            (iy as f64 + 0.5) * self.cell_m,
        ]
    }

    /// Index of the cell holding `p`, clamped to the grid.
    fn cell_of(&self, p: [f64; 2]) -> usize {
        let axis = |x: f64, n: usize| ((x / self.cell_m).floor().max(0.0) as usize).min(n - 1);
        axis(p[1], self.ny) * self.nx + axis(p[0], self.nx)
    }

    /// Cells whose centre is in [lo, hi] along an axis of `n` cells.
    fn span(&self, lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
        let a = (lo / self.cell_m - 0.5).ceil().max(0.0);
        let b = (hi / self.cell_m - 0.5).floor().min((n - 1) as f64);
        (a <= b).then_some((a as usize, b as usize))
    }

    /// Blocks cells whose centre is closer than `threshold_m` to an obstacle, testing only
    /// cells near each obstacle: the cost follows obstacle area, not grid size.
    fn rasterize(&mut self, obstacles: &[Obstacle], threshold_m: f64) {
        for o in obstacles {
            let b = o.aabb().expanded(threshold_m);
            let (Some((x0, x1)), Some((y0, y1))) = (
                self.span(b.min_m[0], b.max_m[0], self.nx),
                self.span(b.min_m[1], b.max_m[1], self.ny),
            ) else {
                continue;
            };
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let k = iy * self.nx + ix;
                    if !self.blocked[k] && distance(o, self.centre(ix, iy)) < threshold_m {
                        self.blocked[k] = true;
                    }
                }
            }
        }
    }

    /// Cells 4-connected to the cell holding `from` (breadth-first). Reachability from the
    /// start covers every leg: waypoints in one component are pairwise connected.
    fn reachable(&self, from: [f64; 2]) -> Vec<bool> {
        let mut seen = vec![false; self.blocked.len()];
        let s = self.cell_of(from);
        if self.blocked[s] {
            return seen;
        }
        seen[s] = true;
        let mut queue = vec![s];
        let mut head = 0;
        while let Some(&k) = queue.get(head) {
            head += 1;
            let (ix, iy) = (k % self.nx, k / self.nx);
            let neighbours = [
                (ix > 0).then(|| k - 1),
                (ix + 1 < self.nx).then_some(k + 1),
                (iy > 0).then(|| k - self.nx),
                (iy + 1 < self.ny).then_some(k + self.nx),
            ];
            for n in neighbours.into_iter().flatten() {
                if !seen[n] && !self.blocked[n] {
                    seen[n] = true;
                    queue.push(n);
                }
            }
        }
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Footprint, ObstacleIndex};

    #[test]
    fn same_seed_same_maze_different_seed_different_maze() {
        let cfg = MazeGenConfig::default();
        let a = generate(&cfg, 42).unwrap();
        assert_eq!(a, generate(&cfg, 42).unwrap());
        assert_ne!(a, generate(&cfg, 43).unwrap());
        assert_ne!(generate(&cfg, 0).unwrap(), generate(&cfg, 1).unwrap());
    }

    /// Re-checks each maze independently: clearance from the index, and a route on a grid
    /// twice as fine that blocks only cells closer than the vehicle radius.
    #[test]
    fn mazes_keep_clearance_and_a_route() {
        // The dense field makes about 40% of first attempts fail the path check.
        let dense = MazeGenConfig {
            obstacle_count_range: [160, 160],
            ..MazeGenConfig::default()
        };
        for (cfg, seeds) in [(MazeGenConfig::default(), 200), (dense, 60)] {
            check_mazes(&cfg, seeds);
        }
    }

    fn check_mazes(cfg: &MazeGenConfig, seeds: u64) {
        let legs = cfg.waypoint_count;
        let max_obstacles = 4 + legs * cfg.blockers_per_leg + cfg.obstacle_count_range[1];
        for seed in 0..seeds {
            let maze = generate(cfg, seed).unwrap();
            assert_eq!(maze.waypoints.len(), cfg.waypoint_count);
            assert!(maze.obstacles.len() <= max_obstacles);
            for o in &maze.obstacles {
                o.validate().unwrap();
            }
            let index = ObstacleIndex::new(maze.obstacles.clone()).unwrap();
            let route: Vec<[f64; 2]> = std::iter::once(maze.start_m)
                .chain(maze.waypoints.iter().copied())
                .collect();
            for p in &route {
                let clear = index.clearance(*p, f64::INFINITY);
                assert!(
                    clear >= cfg.clearance_m,
                    "seed {seed}: {p:?} has clearance {clear}"
                );
            }
            for leg in route.windows(2) {
                let (d, bearing) = (
                    dist(leg[0], leg[1]),
                    (leg[1][1] - leg[0][1]).atan2(leg[1][0] - leg[0][0]),
                );
                assert!(d >= cfg.waypoint_spacing_min_m);
                let line = Footprint::new(lerp(leg[0], leg[1], 0.5), bearing, d / 2.0, 0.0);
                assert!(
                    index.footprint_hits(&line).is_some(),
                    "seed {seed}: straight leg is free"
                );
            }
            let w = maze.waypoints[0];
            let bearing = (w[1] - maze.start_m[1]).atan2(w[0] - maze.start_m[0]);
            let off = (maze.start_heading_rad - bearing + PI).rem_euclid(TAU) - PI;
            assert!(
                off.abs() <= cfg.start_heading_jitter_rad + 1e-9,
                "seed {seed}: heading off by {off}"
            );

            let mut fine = Occupancy::new(cfg.width_m, cfg.height_m, cfg.path_cell_m / 2.0);
            for iy in 0..fine.ny {
                for ix in 0..fine.nx {
                    let c = fine.centre(ix, iy);
                    fine.blocked[iy * fine.nx + ix] =
                        index.clearance(c, cfg.vehicle_radius_m) < cfg.vehicle_radius_m;
                }
            }
            let reached = fine.reachable(maze.start_m);
            for (k, w) in maze.waypoints.iter().enumerate() {
                assert!(
                    reached[fine.cell_of(*w)],
                    "seed {seed}: waypoint {k} unreachable on the fine grid"
                );
            }
        }
    }

    #[test]
    fn walls_off_and_no_blockers() {
        let cfg = MazeGenConfig {
            boundary_walls: false,
            blockers_per_leg: 0,
            obstacle_count_range: [0, 0],
            ..MazeGenConfig::default()
        };
        assert!(generate(&cfg, 1).unwrap().obstacles.is_empty());
    }

    #[test]
    fn blocked_field_reports_why() {
        let cfg = MazeGenConfig {
            obstacle_count_range: [1500, 1500],
            circle_fraction: 1.0,
            circle_radius_range_m: [3.0, 4.0],
            max_attempts: 3,
            ..MazeGenConfig::default()
        };
        let err = generate(&cfg, 9).unwrap_err();
        assert!(
            matches!(
                err,
                MazeError::Exhausted {
                    attempts: 3,
                    last: AttemptFailure::NoPath(_)
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("not reachable"), "{err}");
    }

    #[test]
    fn config_errors_name_the_field() {
        let d = MazeGenConfig::default;
        let cases: Vec<(MazeGenConfig, &str)> = vec![
            (
                MazeGenConfig {
                    width_m: -1.0,
                    ..d()
                },
                "width_m",
            ),
            (
                MazeGenConfig {
                    height_m: f64::NAN,
                    ..d()
                },
                "height_m",
            ),
            (
                MazeGenConfig {
                    obstacle_count_range: [5, 2],
                    ..d()
                },
                "obstacle_count_range",
            ),
            (
                MazeGenConfig {
                    circle_fraction: 0.0,
                    polygon_fraction: 0.0,
                    segment_fraction: 0.0,
                    ..d()
                },
                "fraction",
            ),
            (
                MazeGenConfig {
                    segment_fraction: -0.5,
                    ..d()
                },
                "fraction",
            ),
            (
                MazeGenConfig {
                    circle_radius_range_m: [3.0, 1.0],
                    ..d()
                },
                "circle_radius_range_m",
            ),
            (
                MazeGenConfig {
                    polygon_radius_range_m: [0.0, 1.0],
                    ..d()
                },
                "polygon_radius_range_m",
            ),
            (
                MazeGenConfig {
                    polygon_vertex_count_range: [2, 5],
                    ..d()
                },
                "polygon_vertex_count_range",
            ),
            (
                MazeGenConfig {
                    star_fraction: 1.5,
                    ..d()
                },
                "star_fraction",
            ),
            (
                MazeGenConfig {
                    segment_length_range_m: [5.0, f64::INFINITY],
                    ..d()
                },
                "segment_length_range_m",
            ),
            (
                MazeGenConfig {
                    waypoint_count: 0,
                    ..d()
                },
                "waypoint_count",
            ),
            (
                MazeGenConfig {
                    waypoint_spacing_min_m: 60.0,
                    ..d()
                },
                "waypoint_spacing_min_m",
            ),
            (
                MazeGenConfig {
                    clearance_m: 1.5,
                    ..d()
                },
                "clearance_m",
            ),
            (
                MazeGenConfig {
                    width_m: 10.0,
                    ..d()
                },
                "width_m/height_m",
            ),
            (
                MazeGenConfig {
                    path_cell_m: 0.01,
                    ..d()
                },
                "path_cell_m",
            ),
            (
                MazeGenConfig {
                    vehicle_radius_m: 0.0,
                    ..d()
                },
                "vehicle_radius_m",
            ),
            (
                MazeGenConfig {
                    max_attempts: 0,
                    ..d()
                },
                "max_attempts",
            ),
        ];
        assert!(d().validate().is_ok());
        for (cfg, field) in cases {
            let err = generate(&cfg, 0).unwrap_err();
            assert!(
                matches!(&err, MazeError::InvalidConfig { field: f, .. } if f.contains(field)),
                "{field}: {err}"
            );
        }
    }

    #[test]
    fn yaml_uses_defaults_and_rejects_unknown_fields() {
        let cfg: MazeGenConfig =
            serde_yaml_ng::from_str("width_m: 200\nwaypoint_count: 5").unwrap();
        assert_eq!(
            cfg,
            MazeGenConfig {
                width_m: 200.0,
                waypoint_count: 5,
                ..MazeGenConfig::default()
            }
        );
        assert!(serde_yaml_ng::from_str::<MazeGenConfig>("widht_m: 200").is_err());
        let maze = generate(&cfg, 3).unwrap();
        let back: Maze =
            serde_yaml_ng::from_str(&serde_yaml_ng::to_string(&maze).unwrap()).unwrap();
        assert_eq!(back, maze);
    }

    /// Prints generation time; no assertion, timings on shared machines vary.
    #[test]
    fn generation_timing() {
        let cfg = MazeGenConfig::default();
        let n = 200;
        let t = std::time::Instant::now();
        let obstacles: usize = (0..n)
            .map(|s| generate(&cfg, 1000 + s).map_or(0, |m| m.obstacles.len()))
            .sum();
        let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        println!(
            "default maze: {ms:.3} ms per generate ({:.1} obstacles on average)",
            obstacles as f64 / n as f64
        );
    }
}
