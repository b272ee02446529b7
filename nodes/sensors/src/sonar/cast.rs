//! Exact ray casting against the obstacle grid: ray-shape kernels (circle, segment,
//! filled polygon) and the Amanatides & Woo walk of the `ObstacleIndex` cells, with the
//! rays of one beam's cone sharing the walk and the tests.

use auv_sim::geometry::{Aabb, Obstacle, ObstacleIndex};

/// The ray walk visits one more cell when a hit lies this close to the current cell's
/// far side (m along the ray), so rounding in the cell arithmetic can never hide a
/// nearer hit listed only in the next cell.
const CELL_SLACK_M: f64 = 1e-6;
/// Polygons remembered per ray group so one spanning several cells is tested once.
const RECENT: usize = 8;
/// Cells remembered per ray group (a 10 m ray crosses a handful).
const VISITED: usize = 16;
/// Stands in for 1 / 0 in a ray's slab reciprocals (see `Ray::inv`).
const PARALLEL_INV: f64 = 1e300;

/// A ray in world x-y: origin (m) and unit direction, with the direction's reciprocals
/// for the slab tests.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ray {
    o: [f64; 2],
    d: [f64; 2],
    /// 1 / d per axis, or a huge stand-in along an axis the ray runs parallel to, so the
    /// slab test needs no branch: offsets times it are then either huge (outside the
    /// slab) or of both signs (inside it).
    inv: [f64; 2],
}

impl Ray {
    pub(super) fn new(o: [f64; 2], d: [f64; 2]) -> Ray {
        let inv = |d: f64| if d == 0.0 { PARALLEL_INV } else { 1.0 / d };
        Ray {
            o,
            d,
            inv: [inv(d[0]), inv(d[1])],
        }
    }

    /// The parameter interval (m along the ray) inside the closed box, clipped to
    /// [`t0`, `t1`]; `None` when the ray misses it there.
    #[inline(always)]
    fn clip(&self, b: &Aabb, mut t0: f64, mut t1: f64) -> Option<(f64, f64)> {
        for a in 0..2 {
            let ta = (b.min_m[a] - self.o[a]) * self.inv[a];
            let tb = (b.max_m[a] - self.o[a]) * self.inv[a];
            let (near, far) = if ta < tb { (ta, tb) } else { (tb, ta) };
            // Plain comparisons (cheaper than f64::max/min); a NaN bound is ignored.
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Where the point at offset (`px`, `py`) from the origin lies relative to the ray:
    /// (side, along). side = d x p is the signed distance from the ray's line (positive
    /// to its left); along = d . p is the ray parameter of the point's foot (m).
    #[inline(always)]
    fn relate(&self, px: f64, py: f64) -> (f64, f64) {
        (
            self.d[0] * py - self.d[1] * px,
            self.d[0] * px + self.d[1] * py,
        )
    }
}

/// The smaller of two ray parameters; plain `<` (one instruction) where `f64::min` also
/// sorts out NaN, which the kernels never produce for finite input.
#[inline(always)]
fn nearer(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// `t` if `keep`, else infinity, by bit masking: whether a ray meets a shape is a coin
/// toss to the branch predictor, and a mispredicted branch costs more than the test.
#[inline(always)]
fn hit_if(keep: bool, t: f64) -> f64 {
    let mask = u64::from(keep).wrapping_neg();
    f64::from_bits((t.to_bits() & mask) | (f64::INFINITY.to_bits() & !mask))
}

/// Nearest ray parameter t >= 0 on the closed segment between two points given by
/// [`Ray::relate`]; infinity when the ray misses it. Branch-free but for the rare
/// collinear case.
#[inline(always)]
fn edge_hit((sa, ta): (f64, f64), (sb, tb): (f64, f64)) -> f64 {
    let same_side = (sa > 0.0 && sb > 0.0) | (sa < 0.0 && sb < 0.0);
    if sa == sb && !same_side {
        return collinear_hit(ta, tb);
    }
    let t = ta + (tb - ta) * (sa / (sa - sb));
    hit_if(!same_side & (t >= 0.0), t)
}

/// Both ends on the ray's line: the nearer end ahead, or 0 if the origin lies between.
#[cold]
fn collinear_hit(ta: f64, tb: f64) -> f64 {
    if ta >= 0.0 && tb >= 0.0 {
        nearer(ta, tb)
    } else if ta < 0.0 && tb < 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Nearest t >= 0 where any of the rays (one origin) meets the disc; 0 when they start
/// on or inside it.
#[inline(always)]
fn circle_hit<const N: usize>(rays: &[Ray; N], c: [f64; 2], radius_m: f64) -> f64 {
    let o = rays[0].o;
    let (mx, my) = (o[0] - c[0], o[1] - c[1]);
    let cc = mx * mx + my * my - radius_m * radius_m;
    if cc <= 0.0 {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for ray in rays {
        let b = mx * ray.d[0] + my * ray.d[1];
        let disc = b * b - cc;
        // The nearer root -b - sqrt(disc), written without cancellation; computed even
        // for a miss (then discarded), which is cheaper than branching.
        let t = cc / (-b + disc.max(0.0).sqrt());
        best = nearer(hit_if((b < 0.0) & (disc >= 0.0), t), best);
    }
    best
}

/// Nearest t >= 0 where any of the rays meets the segment.
#[inline(always)]
fn segment_hit<const N: usize>(rays: &[Ray; N], a: [f64; 2], b: [f64; 2]) -> f64 {
    let o = rays[0].o;
    let (ax, ay, bx, by) = (a[0] - o[0], a[1] - o[1], b[0] - o[0], b[1] - o[1]);
    let mut best = f64::INFINITY;
    for ray in rays {
        best = nearer(edge_hit(ray.relate(ax, ay), ray.relate(bx, by)), best);
    }
    best
}

/// Nearest t >= 0 where any of the rays meets the filled polygon; 0 when they start
/// inside. Inside is the even-odd count of edge crossings ahead, with the half-open
/// vertex rule so a ray through a vertex counts it once.
#[inline(always)]
fn polygon_hit<const N: usize>(rays: &[Ray; N], points_m: &[[f64; 2]]) -> f64 {
    let Some(&last) = points_m.last() else {
        return f64::INFINITY;
    };
    let o = rays[0].o;
    let mut a = rays.map(|r| r.relate(last[0] - o[0], last[1] - o[1]));
    let mut best = [f64::INFINITY; N];
    let mut inside = [false; N];
    for &p in points_m {
        let (px, py) = (p[0] - o[0], p[1] - o[1]);
        for k in 0..N {
            let b = rays[k].relate(px, py);
            let t = edge_hit(a[k], b);
            best[k] = nearer(t, best[k]);
            inside[k] ^= ((a[k].0 > 0.0) != (b.0 > 0.0)) & (t < f64::INFINITY);
            a[k] = b;
        }
    }
    (0..N).fold(f64::INFINITY, |m, k| {
        nearer(if inside[k] { 0.0 } else { best[k] }, m)
    })
}

/// Polygons recently tested by one ray group, so one spanning several cells is tested
/// once (circles and segments cost less to retest than to look up).
pub(super) struct Recent {
    ids: [usize; RECENT],
    next: usize,
}

impl Recent {
    pub(super) fn new() -> Recent {
        Recent {
            ids: [usize::MAX; RECENT],
            next: 0,
        }
    }

    /// Whether `i` was seen; remembers it if not.
    #[inline]
    fn seen(&mut self, i: usize) -> bool {
        if self.ids.contains(&i) {
            return true;
        }
        self.ids[self.next % RECENT] = i;
        self.next += 1;
        false
    }
}

/// Nearest t >= 0 where any of the rays meets obstacle `i` (box `b`), or infinity;
/// `limit` (the best hit so far) lets a polygon be skipped when its box lies beyond it.
#[inline(always)]
pub(super) fn obstacle_hit<const N: usize>(
    rays: &[Ray; N],
    o: &Obstacle,
    b: &Aabb,
    i: usize,
    limit: f64,
    recent: &mut Recent,
) -> f64 {
    match o {
        Obstacle::Circle { center_m, radius_m } => circle_hit(rays, *center_m, *radius_m),
        Obstacle::Segment { a_m, b_m } => segment_hit(rays, *a_m, *b_m),
        Obstacle::Polygon { points_m } => {
            if recent.seen(i) || rays.iter().all(|r| r.clip(b, 0.0, limit).is_none()) {
                return f64::INFINITY;
            }
            polygon_hit(rays, points_m)
        }
    }
}

/// Cells already tested (against every ray of a group), so the group's other rays walk
/// through them without testing again; when full, cells are simply tested again.
struct Visited {
    cells: [usize; VISITED],
    len: usize,
}

impl Visited {
    fn new() -> Visited {
        Visited {
            cells: [0; VISITED],
            len: 0,
        }
    }

    /// Remembers cell `k`, known to be new; true (it needs testing).
    #[inline]
    fn record(&mut self, k: usize) -> bool {
        if self.len < VISITED {
            self.cells[self.len] = k;
            self.len += 1;
        }
        true
    }

    /// Whether cell `k` still needs testing; remembers it.
    #[inline]
    fn first_visit(&mut self, k: usize) -> bool {
        let len = self.len.min(VISITED);
        if self.cells[..len].contains(&k) {
            return false;
        }
        if len < VISITED {
            self.cells[len] = k;
            self.len = len + 1;
        }
        true
    }
}

/// The obstacle grid as the ray walk reads it.
pub(super) struct Grid<'a> {
    index: &'a ObstacleIndex,
    obstacles: &'a [Obstacle],
    aabbs: &'a [Aabb],
    bounds: Aabb,
    origin_m: [f64; 2],
    cell_m: f64,
    /// 1 / cell_m, computed as the index computes it, so cells agree with `cell_of`.
    inv_cell: f64,
    dims: [isize; 2],
}

impl<'a> Grid<'a> {
    pub(super) fn new(index: &'a ObstacleIndex) -> Grid<'a> {
        let [nx, ny] = index.dims();
        Grid {
            index,
            obstacles: index.obstacles(),
            aabbs: index.aabbs(),
            bounds: index.bounds(),
            origin_m: index.origin_m(),
            cell_m: index.cell_m(),
            inv_cell: 1.0 / index.cell_m(),
            dims: [nx as isize, ny as isize],
        }
    }

    /// Cell column or row of coordinate `p` along `axis`, clamped to the grid: exactly
    /// `ObstacleIndex::cell_of` (truncation equals its floor-then-clamp for every input),
    /// without a call to a software floor.
    #[inline(always)]
    fn cell_along(&self, axis: usize, p: f64) -> isize {
        let k = ((p - self.origin_m[axis]) * self.inv_cell) as isize;
        k.clamp(0, self.dims[axis] - 1)
    }

    /// Ray parameter where the ray leaves cell column/row `k` along `axis`.
    #[inline(always)]
    fn boundary(&self, ray: &Ray, axis: usize, k: isize) -> f64 {
        let d = ray.d[axis];
        if d == 0.0 {
            return f64::INFINITY;
        }
        let edge = if d > 0.0 { k + 1 } else { k };
        (self.origin_m[axis] + edge as f64 * self.cell_m - ray.o[axis]) * ray.inv[axis]
    }

    /// Distance to the nearest obstacle along any of the rays (one origin), or `max_m` if
    /// none is nearer. Every obstacle met is tested against all the rays at once.
    ///
    /// The first ray (a beam's centre) walks the grid; the others, a few degrees off,
    /// nearly always cross exactly the same cells, and [`Spread`] proves it cheaply
    /// during that walk. Only when it cannot do the others walk too, testing just the
    /// cells not tested yet.
    pub(super) fn cast<const N: usize>(&self, rays: &[Ray; N], max_m: f64) -> f64 {
        let mut best = max_m;
        if self.obstacles.is_empty() {
            return best;
        }
        let mut recent = Recent::new();
        let mut visited = Visited::new();
        let spread = if N > 1 { Spread::new(rays) } else { None };
        let followed = self.walk(
            rays,
            0,
            spread.as_ref(),
            &mut best,
            &mut recent,
            &mut visited,
        );
        if !followed {
            for r in 1..N {
                self.walk(rays, r, None, &mut best, &mut recent, &mut visited);
            }
        }
        best
    }

    /// Walks ray `r` through the cells it crosses in order (Amanatides & Woo), testing
    /// each cell not tested yet against all the rays, and stops after the first cell
    /// with a hit inside its own stretch of the ray. With `spread`, returns whether every
    /// other ray of the group is sure to have crossed the same cells up to the final
    /// best hit (then they need no walk of their own).
    fn walk<const N: usize>(
        &self,
        rays: &[Ray; N],
        r: usize,
        spread: Option<&Spread>,
        best: &mut f64,
        recent: &mut Recent,
        visited: &mut Visited,
    ) -> bool {
        let ray = &rays[r];
        // Every obstacle lies inside the grid: only the ray's stretch inside it counts.
        let Some((t_in, t_out)) = ray.clip(&self.bounds, 0.0, *best) else {
            return false;
        };
        // Rays entering the grid from outside may enter at different cells.
        let mut sure = spread.is_some() && t_in == 0.0;
        let mut cell = [
            self.cell_along(0, ray.o[0] + ray.d[0] * t_in),
            self.cell_along(1, ray.o[1] + ray.d[1] * t_in),
        ];
        // signum(0) is 1, but an axis the ray runs parallel to never steps (t_next inf).
        let step = [ray.d[0].signum() as isize, ray.d[1].signum() as isize];
        let mut t_next = [
            self.boundary(ray, 0, cell[0]),
            self.boundary(ray, 1, cell[1]),
        ];
        // A ray crosses at most nx + ny cells; the bound also guards against NaN.
        for _ in 0..self.dims[0] + self.dims[1] + 1 {
            let key = cell[1] as usize * self.dims[0] as usize + cell[0] as usize;
            // The first walk never meets a cell twice, so it only records them.
            if N == 1 || (r == 0 && visited.record(key)) || (r > 0 && visited.first_visit(key)) {
                for &i in self.index.cell(cell[0] as usize, cell[1] as usize) {
                    let (o, b) = (&self.obstacles[i], &self.aabbs[i]);
                    *best = nearer(obstacle_hit(rays, o, b, i, *best, recent), *best);
                }
            }
            let t_exit = nearer(t_next[0], t_next[1]);
            if *best < t_exit - CELL_SLACK_M || t_exit > t_out + CELL_SLACK_M {
                if let (true, Some(spread)) = (sure, spread) {
                    sure = spread.ends_in_cell(self, ray, cell, nearer(*best, t_out));
                }
                return sure;
            }
            let axis = if t_next[0] <= t_next[1] { 0 } else { 1 };
            if let (true, Some(spread)) = (sure, spread) {
                sure = spread.crosses_same_edge(self, ray, axis, t_next[axis], cell);
            }
            cell[axis] += step[axis];
            if !(0..self.dims[axis]).contains(&cell[axis]) {
                return sure;
            }
            t_next[axis] = self.boundary(ray, axis, cell[axis]);
        }
        false
    }
}

/// How far the other rays of a group stray from the first, to prove they cross the same
/// cells. Two rays from one origin cross the same cells up to a distance when (a) their
/// points there lie in one cell, so they cross the same grid lines, and (b) on every
/// line crossed they cross the same cell edge, so no grid corner lies between them and
/// they cross the lines in the same order.
#[derive(Debug, Clone, Copy)]
struct Spread {
    /// Per axis a: the most another ray's crossing of a grid line perpendicular to a
    /// may lie from the first ray's crossing, along the line, per metre the first ray
    /// has travelled.
    cross: [f64; 2],
    /// The most another ray's point may lie from the first ray's at the same
    /// distance, per metre travelled.
    end: f64,
}

impl Spread {
    /// `None` when a ray heads the other way from the first along an axis (the bounds
    /// below assume they all cross each line the same way).
    fn new<const N: usize>(rays: &[Ray; N]) -> Option<Spread> {
        let (d0, inv0) = (rays[0].d, rays[0].inv);
        let mut cross = [0.0f64; 2];
        let mut end = 0.0f64;
        for ray in &rays[1..] {
            let (d, inv) = (ray.d, ray.inv);
            if d[0] * d0[0] < 0.0 || d[1] * d0[1] < 0.0 {
                return None;
            }
            for a in 0..2 {
                let b = 1 - a;
                // Crossing the line at distance |dist_a| along a, a ray of direction d
                // has moved dist_a * d[b] / d[a] along b; the first ray travelled
                // dist_a / |d0[a]|. An axis a ray runs parallel to is never crossed by
                // it, but may be by another: infinitely unsure then.
                let dev = if d[a] == 0.0 || d0[a] == 0.0 {
                    f64::INFINITY
                } else {
                    (d[b] * inv[a] - d0[b] * inv0[a]).abs() * d0[a].abs()
                };
                cross[a] = cross[a].max(dev);
            }
            let (ex, ey) = (d[0] - d0[0], d[1] - d0[1]);
            end = end.max((ex * ex + ey * ey).sqrt());
        }
        Some(Spread { cross, end })
    }

    /// Whether every ray crosses, as the first does at `t` m, the grid line leaving
    /// `cell` along `axis` through that cell's own edge.
    #[inline(always)]
    fn crosses_same_edge(
        &self,
        grid: &Grid,
        ray: &Ray,
        axis: usize,
        t: f64,
        cell: [isize; 2],
    ) -> bool {
        let b = 1 - axis;
        let q = ray.o[b] + ray.d[b] * t;
        let lo = grid.origin_m[b] + cell[b] as f64 * grid.cell_m;
        let margin = nearer(q - lo, lo + grid.cell_m - q);
        margin > t * self.cross[axis] + CELL_SLACK_M
    }

    /// Whether every ray's point at `t` m lies in `cell`, as the first ray's does.
    #[inline(always)]
    fn ends_in_cell(&self, grid: &Grid, ray: &Ray, cell: [isize; 2], t: f64) -> bool {
        let reach = t * self.end + CELL_SLACK_M;
        (0..2).all(|a| {
            let p = ray.o[a] + ray.d[a] * t;
            let lo = grid.origin_m[a] + cell[a] as f64 * grid.cell_m;
            nearer(p - lo, lo + grid.cell_m - p) > reach
        })
    }
}
