//! Distance to go along the shortest free path to a goal, over a grid of the obstacle
//! field: the ground truth a training reward can measure progress with where the
//! straight-line range would reward driving into a pocket between the vehicle and the
//! goal (the simulator's ground truth, over the true obstacles), and the onboard
//! planner's route over the obstacles its own sonar has echoed.

use crate::{Aabb, ObstacleIndex, distance};

/// Cost of a metre inside an obstacle's clearance, on top of the metre itself, at the
/// obstacle (falling linearly to none at the clearance), so the shortest path keeps
/// its distance rather than cutting corners.
const INSIDE_COST: f64 = 8.0;

/// Grid margin around the obstacles and the goal, m, so a vehicle outside every
/// obstacle's box still lies on the grid.
const MARGIN_M: f64 = 10.0;

/// Each cell's distance to the nearest obstacle, capped at `max_m`, m (as
/// [`ObstacleIndex::clearance`] at the cell centres): each obstacle visits the cells
/// within `max_m` of its box, which costs far less than a query per cell.
fn clearances(
    index: &ObstacleIndex,
    area: &Aabb,
    cell_m: f64,
    n: [usize; 2],
    max_m: f64,
) -> Vec<f64> {
    let max_m = max_m.max(0.0);
    let mut clear = vec![max_m; n[0] * n[1]];
    if max_m == 0.0 {
        return clear;
    }
    for (ob, b) in index.obstacles().iter().zip(index.aabbs()) {
        // Cells whose centre min + (i + 0.5) cell lies within max_m of the box.
        let range = |a: usize| {
            let to_cell = |v: f64| (v - area.min_m[a]) / cell_m - 0.5;
            let lo = to_cell(b.min_m[a] - max_m).ceil().max(0.0) as usize;
            let hi = to_cell(b.max_m[a] + max_m).floor();
            (hi >= 0.0).then(|| lo..=(hi as usize).min(n[a] - 1))
        };
        let (Some(xs), Some(ys)) = (range(0), range(1)) else {
            continue;
        };
        for iy in ys {
            let y = area.min_m[1] + (iy as f64 + 0.5) * cell_m;
            let out_y = (b.min_m[1] - y).max(y - b.max_m[1]).max(0.0);
            for ix in xs.clone() {
                let k = iy * n[0] + ix;
                let x = area.min_m[0] + (ix as f64 + 0.5) * cell_m;
                // The box is never farther than the obstacle: skip what cannot be nearer.
                let out_x = (b.min_m[0] - x).max(x - b.max_m[0]).max(0.0);
                if out_x * out_x + out_y * out_y < clear[k] * clear[k] {
                    clear[k] = clear[k].min(distance(ob, [x, y]));
                }
            }
        }
    }
    clear
}

/// Distances to one goal at the centres of a square grid, m.
///
/// The distances are settled lazily: a query settles the cells round it (Dijkstra's
/// algorithm, resumed where the last query left it) and no more, because the planner
/// rebuilds its field every few steps and only ever asks near the vehicle. A settled
/// distance is final, so every answer is exactly what a fully settled field gives.
#[derive(Debug, Clone)]
pub struct DistanceField {
    origin_m: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Final where below the search's frontier, tentative (or infinite) above it.
    distance_m: Vec<f64>,
    search: Search,
}

/// Dijkstra's algorithm with a bucket queue (Dial's), resumable: buckets half the
/// shortest step wide (a cell at the lowest cost), so a step always lands in a later
/// bucket and the cells of one bucket cannot lower each other's distance; any order
/// within a bucket settles them, and the distances are exactly those of a priority
/// queue. Pushing and popping cost O(1) instead of a heap's O(log n).
#[derive(Debug, Clone)]
struct Search {
    blocked: Vec<bool>,
    cost: Vec<f64>,
    /// The goal's cell.
    start: usize,
    /// Lengths of the steps to [`NEIGHBOURS`], m.
    steps: [f64; 8],
    /// Bucket width, m, and the ring of buckets of (distance, cell) entries.
    width: f64,
    buckets: Vec<Vec<(f64, usize)>>,
    /// Buckets before this one are done: every distance below `current * width` is
    /// final.
    current: usize,
    queued: usize,
    /// The largest finite distance, once asked for (which settles the whole grid):
    /// what a point with no reachable cell around it gets (deep inside an obstacle,
    /// past a collision).
    worst_m: Option<f64>,
}

/// The 8 neighbours of a cell (dx, dy).
const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
    (1, 1),
];

impl DistanceField {
    /// The field of `goal_m` (world x-y, m) among `index`'s obstacles, for a vehicle
    /// that needs `clearance_m` from them, on cells of `cell_m` (8-connected), over a
    /// grid holding the obstacles, the goal and the points of `cover_m`.
    ///
    /// A path never leaves a cell closer than `cell_m` to an obstacle, so no step
    /// crosses a wall of no thickness; such a cell next to free water still gets a
    /// distance (the way in, at the full inside cost), so the field is defined wherever
    /// the vehicle's centre can be before its hull touches.
    pub fn new(
        index: &ObstacleIndex,
        goal_m: [f64; 2],
        cover_m: &[[f64; 2]],
        clearance_m: f64,
        cell_m: f64,
    ) -> Self {
        let mut area = index.bounds();
        for p in cover_m.iter().chain([&goal_m]) {
            for (a, &v) in p.iter().enumerate() {
                area.min_m[a] = area.min_m[a].min(v);
                area.max_m[a] = area.max_m[a].max(v);
            }
        }
        for a in 0..2 {
            area.min_m[a] -= MARGIN_M;
            area.max_m[a] += MARGIN_M;
        }
        let cells = |a: usize| ((area.max_m[a] - area.min_m[a]) / cell_m).ceil().max(1.0) as usize;
        let (nx, ny) = (cells(0), cells(1));
        let clear = clearances(index, &area, cell_m, [nx, ny], clearance_m);
        let blocked: Vec<bool> = clear.iter().map(|&c| c < cell_m).collect();
        let cost: Vec<f64> = clear
            .iter()
            .zip(&blocked)
            .map(|(&c, &b)| match b {
                true => 1.0 + INSIDE_COST,
                false => 1.0 + INSIDE_COST * (1.0 - c / clearance_m).max(0.0),
            })
            .collect();
        let steps = NEIGHBOURS.map(|(dx, dy)| cell_m * f64::from((dx * dx + dy * dy) as u8).sqrt());
        let width = cell_m / 2.0;
        let longest = steps.iter().copied().fold(0.0, f64::max) * (1.0 + INSIDE_COST);
        let ring = (longest / width).ceil() as usize + 2;
        let mut field = DistanceField {
            origin_m: area.min_m,
            cell_m,
            nx,
            ny,
            distance_m: vec![f64::INFINITY; nx * ny],
            search: Search {
                blocked,
                cost,
                start: 0,
                steps,
                width,
                buckets: vec![Vec::new(); ring],
                current: 0,
                queued: 0,
                worst_m: None,
            },
        };
        let start = field.cell_of(goal_m);
        let c = [
            area.min_m[0] + ((start % nx) as f64 + 0.5) * cell_m,
            area.min_m[1] + ((start / nx) as f64 + 0.5) * cell_m,
        ];
        let d0 = (c[0] - goal_m[0]).hypot(c[1] - goal_m[1]);
        field.distance_m[start] = d0;
        field.search.start = start;
        field.search.current = field.search.bucket(d0);
        field.search.push(d0, start);
        field
    }

    /// Whether cell `k`'s distance is final.
    fn settled(&self, k: usize) -> bool {
        self.search.queued == 0
            || self.distance_m[k] < self.search.current as f64 * self.search.width
    }

    /// Settles the next bucket's cells.
    fn settle_bucket(&mut self) {
        let ring = self.search.buckets.len();
        let slot = self.search.current % ring;
        let mut here = std::mem::take(&mut self.search.buckets[slot]);
        while let Some((d, k)) = here.pop() {
            self.search.queued -= 1;
            if d <= self.distance_m[k] {
                self.expand(k, d);
            }
        }
        self.search.buckets[slot] = here;
        self.search.current += 1;
    }

    /// The largest finite distance of the fully settled field.
    fn worst_m(&mut self) -> f64 {
        while self.search.queued > 0 {
            self.settle_bucket();
        }
        let distance = &self.distance_m;
        *self.search.worst_m.get_or_insert_with(|| {
            distance
                .iter()
                .copied()
                .filter(|d| d.is_finite())
                .fold(0.0, f64::max)
        })
    }

    /// Relaxes the neighbours of cell `k`, at distance `d`, queueing each whose
    /// distance it lowers. Blocked cells (but the goal's) get a distance and pass none
    /// on.
    #[inline(always)]
    fn expand(&mut self, k: usize, d: f64) {
        let steps = self.search.steps;
        let search = &mut self.search;
        if search.blocked[k] && k != search.start {
            return;
        }
        let (nx, ny) = (self.nx, self.ny);
        let (ix, iy) = (k % nx, k / nx);
        let cost_k = search.cost[k];
        let distance = &mut self.distance_m;
        let mut relax = |j: usize, step: f64| {
            let next = d + step * (cost_k + search.cost[j]) / 2.0;
            if next < distance[j] {
                distance[j] = next;
                search.push(next, j);
            }
        };
        if ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny {
            // Inside the border (almost every cell): no neighbour is off the grid.
            for (&(dx, dy), &step) in NEIGHBOURS.iter().zip(&steps) {
                relax(k.wrapping_add_signed(dy * nx as isize + dx), step);
            }
            return;
        }
        for (&(dx, dy), &step) in NEIGHBOURS.iter().zip(&steps) {
            let (jx, jy) = (ix as isize + dx, iy as isize + dy);
            if jx < 0 || jy < 0 || jx >= nx as isize || jy >= ny as isize {
                continue;
            }
            relax(jy as usize * nx + jx as usize, step);
        }
    }

    /// The cell holding `p`, clamped to the grid.
    fn cell_of(&self, p: [f64; 2]) -> usize {
        let axis = |a: usize, n: usize| {
            let k = ((p[a] - self.origin_m[a]) / self.cell_m).floor();
            k.clamp(0.0, (n - 1) as f64) as usize
        };
        axis(1, self.ny) * self.nx + axis(0, self.nx)
    }

    /// Distance to go from `p` (world x-y, m), bilinear between cell centres; a point
    /// off the grid adds its straight distance to the grid's edge. Settles the cells
    /// the answer needs first.
    pub fn distance_m(&mut self, p: [f64; 2]) -> f64 {
        let mut off = 0.0f64;
        let mut at = [0usize; 2];
        let mut frac = [0.0; 2];
        for (a, n) in [(0, self.nx), (1, self.ny)] {
            let u = (p[a] - self.origin_m[a]) / self.cell_m - 0.5;
            let top = (n - 1) as f64;
            let clamped = u.clamp(0.0, top);
            off = off.hypot((u - clamped) * self.cell_m);
            let base = clamped.floor().min((n.max(2) - 2) as f64);
            at[a] = base as usize;
            frac[a] = clamped - base;
        }
        // The corners with a weight, each with its weight.
        let corners = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(dx, dy)| {
            let x = (at[0] + dx).min(self.nx - 1);
            let y = (at[1] + dy).min(self.ny - 1);
            let w = match dx {
                0 => 1.0 - frac[0],
                _ => frac[0],
            } * match dy {
                0 => 1.0 - frac[1],
                _ => frac[1],
            };
            (y * self.nx + x, w)
        });
        while !corners.iter().all(|&(k, w)| w <= 0.0 || self.settled(k)) {
            self.settle_bucket();
        }
        // Bilinear over the corners that have a distance, reweighted.
        let (mut sum, mut weight) = (0.0, 0.0);
        for (k, w) in corners {
            let d = self.distance_m[k];
            if d.is_finite() && w > 0.0 {
                sum += w * d;
                weight += w;
            }
        }
        off + if weight > 0.0 {
            sum / weight
        } else {
            self.worst_m()
        }
    }
}

impl Search {
    fn bucket(&self, d: f64) -> usize {
        (d / self.width) as usize
    }

    fn push(&mut self, d: f64, k: usize) {
        let slot = self.bucket(d) % self.buckets.len();
        self.buckets[slot].push((d, k));
        self.queued += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Obstacle;

    fn wall_field() -> DistanceField {
        // A wall from (10, -10) to (10, 10) between the vehicle and a goal at (20, 0).
        let index = ObstacleIndex::new(vec![Obstacle::Segment {
            a_m: [10.0, -10.0],
            b_m: [10.0, 10.0],
        }])
        .unwrap();
        DistanceField::new(&index, [20.0, 0.0], &[], 1.0, 0.25)
    }

    #[test]
    fn the_clearance_grid_is_the_index_query_at_every_cell() {
        let index = ObstacleIndex::new(vec![
            Obstacle::circle(1.0, 2.0, 0.25),
            Obstacle::circle(1.3, 2.1, 0.25),
            Obstacle::Segment {
                a_m: [-4.0, -1.0],
                b_m: [3.0, -2.5],
            },
            Obstacle::Polygon {
                points_m: vec![[5.0, 5.0], [8.0, 5.0], [6.0, 9.0]],
            },
        ])
        .unwrap();
        let area = Aabb {
            min_m: [-9.0, -7.0],
            max_m: [12.0, 14.0],
        };
        let (cell, n) = (0.5, [42, 42]);
        for max_m in [0.0, 0.7, 2.5] {
            let grid = clearances(&index, &area, cell, n, max_m);
            for (k, got) in grid.iter().enumerate() {
                let c = [
                    area.min_m[0] + ((k % n[0]) as f64 + 0.5) * cell,
                    area.min_m[1] + ((k / n[0]) as f64 + 0.5) * cell,
                ];
                assert_eq!(
                    *got,
                    index.clearance(c, max_m),
                    "cell {k} at {c:?}, max {max_m}"
                );
            }
        }
    }

    /// The fixed point of relaxing every cell until nothing changes (Bellman-Ford),
    /// which any correct shortest-path order reaches.
    fn relaxed(mut field: DistanceField) -> Vec<f64> {
        loop {
            let before = field.distance_m.clone();
            for k in 0..before.len() {
                let d = field.distance_m[k];
                if d.is_finite() {
                    field.expand(k, d);
                }
            }
            if field.distance_m == before {
                return before;
            }
        }
    }

    fn obstacles() -> ObstacleIndex {
        ObstacleIndex::new(vec![
            Obstacle::circle(1.0, 2.0, 1.5),
            Obstacle::circle(6.0, -3.0, 0.3),
            Obstacle::Segment {
                a_m: [-4.0, -1.0],
                b_m: [3.0, -2.5],
            },
            Obstacle::Segment {
                a_m: [-6.0, 4.0],
                b_m: [-6.0, -8.0],
            },
            Obstacle::Polygon {
                points_m: vec![[5.0, 5.0], [8.0, 5.0], [6.0, 9.0]],
            },
        ])
        .unwrap()
    }

    #[test]
    fn the_bucket_queue_gives_exactly_the_shortest_distances() {
        let index = obstacles();
        for (goal, clearance, cell) in [([0.3, -0.4], 2.5, 0.5), ([9.0, 2.0], 1.0, 0.25)] {
            let field = || DistanceField::new(&index, goal, &[[-12.0, 3.0]], clearance, cell);
            let mut settled = field();
            while settled.search.queued > 0 {
                settled.settle_bucket();
            }
            let want = relaxed(field());
            let reached = want.iter().filter(|d| d.is_finite()).count();
            assert!(
                reached * 10 > want.len() * 9,
                "{reached} of {} cells reached",
                want.len()
            );
            assert_eq!(settled.distance_m, want, "goal {goal:?}");
        }
    }

    #[test]
    fn lazy_answers_are_those_of_the_settled_field() {
        let index = obstacles();
        let mut lazy = DistanceField::new(&index, [9.0, 2.0], &[[-12.0, 3.0]], 2.5, 0.5);
        let mut settled = lazy.clone();
        while settled.search.queued > 0 {
            settled.settle_bucket();
        }
        // Near the goal (little settled), then farther, then inside an obstacle (where
        // no corner is reached: the whole grid) and off the grid.
        for p in [[9.2, 2.1], [8.0, 0.0], [7.4, 2.2]] {
            assert_eq!(lazy.distance_m(p), settled.distance_m(p), "{p:?}");
        }
        assert!(
            lazy.search.queued > 0,
            "the lazy field settled only part of the grid"
        );
        for p in [
            [-3.0, 0.5],
            [-5.9, -2.0],
            [-10.0, 8.0],
            [1.0, 2.0],
            [0.0, 60.0],
            [9.0, 2.0],
        ] {
            assert_eq!(lazy.distance_m(p), settled.distance_m(p), "{p:?}");
        }
        assert_eq!(lazy.search.queued, 0);
    }

    #[test]
    fn open_water_is_the_straight_distance() {
        let index = ObstacleIndex::new(vec![Obstacle::Circle {
            center_m: [-30.0, -30.0],
            radius_m: 1.0,
        }])
        .unwrap();
        let mut field = DistanceField::new(&index, [0.0, 0.0], &[[-8.0, 10.0]], 1.0, 0.25);
        for p in [[5.0f64, 0.0], [3.0, 4.0], [-6.0, 8.0]] {
            let straight = p[0].hypot(p[1]);
            let d = field.distance_m(p);
            // 8-connected paths are at most 8 % longer than straight ones.
            assert!(
                d >= straight - 0.3 && d <= straight * 1.09 + 0.3,
                "{p:?}: {d}"
            );
        }
    }

    #[test]
    fn a_wall_in_the_way_is_gone_around() {
        let mut field = wall_field();
        // Straight through: 20 m; round an end: 2 * hypot(10, 10) = 28.3 m and a little
        // more for the clearance.
        let d = field.distance_m([0.0, 0.0]);
        assert!((28.3..32.0).contains(&d), "{d}");
        // Next to the wall's end the way round is short; behind its middle it is long.
        assert!(field.distance_m([9.0, 11.5]) < field.distance_m([9.0, 0.0]) - 8.0);
    }

    #[test]
    fn inside_the_clearance_costs_more_than_outside() {
        let mut field = wall_field();
        // 0.2 m from the wall (a touch of the hull) the way out through the clearance
        // costs metres more than from 2 m, though the way round is about as long; and
        // no distance leaks through the wall from the goal's side.
        let inside = field.distance_m([9.8, 0.0]);
        let outside = field.distance_m([8.0, 0.0]);
        assert!(
            inside.is_finite() && inside > outside + 2.0,
            "{inside} {outside}"
        );
        assert!(field.distance_m([10.2, 0.0]) < inside - 10.0);
    }

    #[test]
    fn points_off_the_grid_add_their_distance_to_it() {
        let mut field = wall_field();
        let edge = field.distance_m([20.0, 16.0]);
        let beyond = field.distance_m([20.0, 116.0]);
        assert!((beyond - edge - 100.0).abs() < 1.0, "{edge} {beyond}");
    }
}
