//! Obstacle geometry in the world x-y plane (ENU, metres): the shapes a scenario
//! writes, the vehicle hull seen from above, exact intersection and distance tests,
//! and a uniform-grid index that keeps queries cheap with thousands of obstacles; and
//! the shortest free path over a grid of them ([`geodesic`]); and dead reckoning
//! ([`reckoning`]). Its own crate so that the
//! vehicle-side planner (auv_policy) shares it with the simulator without linking it.

pub mod geodesic;
pub mod reckoning;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

type V = Vector2<f64>;

/// Upper bound on grid cell entries, so a tiny cell size cannot exhaust memory.
const MAX_CELL_ENTRIES: u64 = 1 << 24;
/// Most cells along one axis when the cell size is chosen automatically.
const MAX_AUTO_DIM: f64 = 1024.0;
/// Slack added to query boxes so rounding in a box never hides a touching obstacle.
const QUERY_SLACK_M: f64 = 1e-9;

/// Why an obstacle or an index cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    #[error("non-finite coordinate in {0}")]
    NonFinite(&'static str),
    #[error("circle radius_m must be positive and finite, got {0}")]
    BadRadius(f64),
    #[error("polygon needs at least 3 points, got {0}")]
    TooFewPoints(usize),
    #[error("polygon points {0} and {1} coincide")]
    RepeatedPoint(usize, usize),
    #[error("polygon has zero area (all points collinear)")]
    ZeroArea,
    #[error("polygon is self-intersecting: edges {0} and {1} touch or cross")]
    SelfIntersecting(usize, usize),
    #[error("segment is degenerate: a_m equals b_m")]
    DegenerateSegment,
    #[error("obstacle {index}: {source}")]
    InvalidObstacle {
        index: usize,
        source: Box<GeometryError>,
    },
    #[error("cell size must be positive and finite, got {0}")]
    BadCellSize(f64),
    #[error("grid would need {0} cell entries (limit {MAX_CELL_ENTRIES}); use a larger cell size")]
    GridTooLarge(u64),
}

/// An obstacle as written in scenario YAML, e.g. `{type: circle, center_m: [3, 4], radius_m: 1}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A round rock.
    Circle { center_m: [f64; 2], radius_m: f64 },
    /// A simple polygon (convex or concave, either winding), filled.
    Polygon { points_m: Vec<[f64; 2]> },
    /// A zero-thickness wall, or a pipe seen from above.
    Segment { a_m: [f64; 2], b_m: [f64; 2] },
}

impl Obstacle {
    /// A circle of radius `r` m centred on (`x`, `y`) m.
    pub fn circle(x: f64, y: f64, r: f64) -> Obstacle {
        Obstacle::Circle {
            center_m: [x, y],
            radius_m: r,
        }
    }

    /// A segment from `a` to `b`, m.
    pub fn segment(a: [f64; 2], b: [f64; 2]) -> Obstacle {
        Obstacle::Segment { a_m: a, b_m: b }
    }

    /// A polygon through `points`, m.
    pub fn polygon(points: &[[f64; 2]]) -> Obstacle {
        Obstacle::Polygon {
            points_m: points.to_vec(),
        }
    }

    /// Checks the shape is well formed, so distance and intersection tests are meaningful.
    pub fn validate(&self) -> Result<(), GeometryError> {
        match self {
            Obstacle::Circle { center_m, radius_m } => {
                finite(center_m, "circle center_m")?;
                if !(radius_m.is_finite() && *radius_m > 0.0) {
                    return Err(GeometryError::BadRadius(*radius_m));
                }
                Ok(())
            }
            Obstacle::Polygon { points_m } => validate_polygon(points_m),
            Obstacle::Segment { a_m, b_m } => {
                finite(a_m, "segment a_m")?;
                finite(b_m, "segment b_m")?;
                if a_m == b_m {
                    return Err(GeometryError::DegenerateSegment);
                }
                Ok(())
            }
        }
    }

    /// The smallest axis-aligned box holding the shape.
    pub fn aabb(&self) -> Aabb {
        match self {
            Obstacle::Circle { center_m, radius_m } => Aabb::around(*center_m, *radius_m),
            Obstacle::Polygon { points_m } => Aabb::from_points(points_m),
            Obstacle::Segment { a_m, b_m } => Aabb::from_points(&[*a_m, *b_m]),
        }
    }
}

fn finite(p: &[f64; 2], what: &'static str) -> Result<(), GeometryError> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::NonFinite(what))
    }
}

fn validate_polygon(pts: &[[f64; 2]]) -> Result<(), GeometryError> {
    let n = pts.len();
    if n < 3 {
        return Err(GeometryError::TooFewPoints(n));
    }
    for p in pts {
        finite(p, "polygon points_m")?;
    }
    for i in 0..n {
        if pts[i] == pts[(i + 1) % n] {
            return Err(GeometryError::RepeatedPoint(i, (i + 1) % n));
        }
    }
    if signed_area(pts) == 0.0 {
        return Err(GeometryError::ZeroArea);
    }
    let edge = |i: usize| (v(pts[i]), v(pts[(i + 1) % n]));
    for i in 0..n {
        for j in i + 1..n {
            let ((a, b), (c, d)) = (edge(i), edge(j));
            let bad = if j == i + 1 || (i == 0 && j == n - 1) {
                // Adjacent edges share one vertex; they may only meet there, so fold-backs fail.
                let (s, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                cross(p - s, q - s) == 0.0 && (p - s).dot(&(q - s)) > 0.0
            } else {
                segments_touch(a, b, c, d)
            };
            if bad {
                return Err(GeometryError::SelfIntersecting(i, j));
            }
        }
    }
    Ok(())
}

/// An axis-aligned box; inclusive on all sides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    pub min_m: [f64; 2],
    pub max_m: [f64; 2],
}

impl Aabb {
    /// The square of half side `half_m` around `center_m`.
    pub fn around(center_m: [f64; 2], half_m: f64) -> Self {
        Aabb {
            min_m: [center_m[0] - half_m, center_m[1] - half_m],
            max_m: [center_m[0] + half_m, center_m[1] + half_m],
        }
    }

    /// The box holding `points`; an empty slice gives an empty box that meets nothing.
    pub fn from_points(points: &[[f64; 2]]) -> Self {
        let empty = Aabb {
            min_m: [f64::INFINITY; 2],
            max_m: [f64::NEG_INFINITY; 2],
        };
        points.iter().fold(empty, |b, p| Aabb {
            min_m: [b.min_m[0].min(p[0]), b.min_m[1].min(p[1])],
            max_m: [b.max_m[0].max(p[0]), b.max_m[1].max(p[1])],
        })
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min_m: [self.min_m[0].min(o.min_m[0]), self.min_m[1].min(o.min_m[1])],
            max_m: [self.max_m[0].max(o.max_m[0]), self.max_m[1].max(o.max_m[1])],
        }
    }

    pub fn expanded(&self, m: f64) -> Aabb {
        Aabb {
            min_m: [self.min_m[0] - m, self.min_m[1] - m],
            max_m: [self.max_m[0] + m, self.max_m[1] + m],
        }
    }

    pub fn intersects(&self, o: &Aabb) -> bool {
        self.min_m[0] <= o.max_m[0]
            && o.min_m[0] <= self.max_m[0]
            && self.min_m[1] <= o.max_m[1]
            && o.min_m[1] <= self.max_m[1]
    }

    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.min_m[0]..=self.max_m[0]).contains(&p[0])
            && (self.min_m[1]..=self.max_m[1]).contains(&p[1])
    }

    /// Distance from `p` to the box (0 inside): a lower bound on the distance to its contents.
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        let dx = (self.min_m[0] - p[0]).max(p[0] - self.max_m[0]).max(0.0);
        let dy = (self.min_m[1] - p[1]).max(p[1] - self.max_m[1]).max(0.0);
        dx.hypot(dy)
    }
}

/// The vehicle hull seen from above: a rectangle centred on `center_m`, its long axis
/// along `heading_rad` (ENU yaw). Half sizes are expected to be non-negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Footprint {
    pub center_m: [f64; 2],
    pub heading_rad: f64,
    pub half_length_m: f64,
    pub half_width_m: f64,
}

impl Footprint {
    pub fn new(
        center_m: [f64; 2],
        heading_rad: f64,
        half_length_m: f64,
        half_width_m: f64,
    ) -> Self {
        Footprint {
            center_m,
            heading_rad,
            half_length_m,
            half_width_m,
        }
    }

    pub fn aabb(&self) -> Aabb {
        let (s, c) = self.heading_rad.sin_cos();
        let (l, w) = (self.half_length_m, self.half_width_m);
        let ex = c.abs() * l + s.abs() * w;
        let ey = s.abs() * l + c.abs() * w;
        Aabb {
            min_m: [self.center_m[0] - ex, self.center_m[1] - ey],
            max_m: [self.center_m[0] + ex, self.center_m[1] + ey],
        }
    }

    /// Exact overlap test (touching counts as a hit).
    pub fn intersects(&self, o: &Obstacle) -> bool {
        Rect::new(self).intersects(o)
    }
}

/// A footprint with its axes precomputed, so one trig call serves many obstacles.
struct Rect {
    c: V,
    u: V,
    w: V,
    hl: f64,
    hw: f64,
}

impl Rect {
    fn new(f: &Footprint) -> Self {
        let (s, c) = f.heading_rad.sin_cos();
        Rect {
            c: v(f.center_m),
            u: V::new(c, s),
            w: V::new(-s, c),
            hl: f.half_length_m,
            hw: f.half_width_m,
        }
    }

    /// World point to rectangle coordinates (x along heading, y to port).
    fn local(&self, p: [f64; 2]) -> V {
        let d = v(p) - self.c;
        V::new(d.dot(&self.u), d.dot(&self.w))
    }

    fn intersects(&self, o: &Obstacle) -> bool {
        match o {
            Obstacle::Circle { center_m, radius_m } => {
                let p = self.local(*center_m);
                // max/min rather than clamp: clamp panics on bad half sizes, these cannot.
                let q = V::new(
                    p.x.max(-self.hl).min(self.hl),
                    p.y.max(-self.hw).min(self.hw),
                );
                (p - q).norm_squared() <= radius_m * radius_m
            }
            Obstacle::Segment { a_m, b_m } => self.hits_segment(self.local(*a_m), self.local(*b_m)),
            Obstacle::Polygon { points_m } => {
                let Some(last) = points_m.last() else {
                    return false;
                };
                let mut prev = self.local(*last);
                for p in points_m {
                    let cur = self.local(*p);
                    if self.hits_segment(prev, cur) {
                        return true;
                    }
                    prev = cur;
                }
                // No edge meets the rectangle: it is either wholly inside or wholly outside.
                point_in_polygon([self.c.x, self.c.y], points_m)
            }
        }
    }

    /// Separating-axis test of a local-frame segment against the rectangle.
    fn hits_segment(&self, a: V, b: V) -> bool {
        if a.x.max(b.x) < -self.hl
            || a.x.min(b.x) > self.hl
            || a.y.max(b.y) < -self.hw
            || a.y.min(b.y) > self.hw
        {
            return false;
        }
        let n = V::new(a.y - b.y, b.x - a.x);
        n.dot(&a).abs() <= self.hl * n.x.abs() + self.hw * n.y.abs()
    }
}

/// Distance from `p` to the obstacle; 0 on or inside circles and polygons.
pub fn distance(o: &Obstacle, p: [f64; 2]) -> f64 {
    match o {
        Obstacle::Circle { center_m, radius_m } => {
            ((v(p) - v(*center_m)).norm() - radius_m).max(0.0)
        }
        Obstacle::Segment { a_m, b_m } => point_segment_distance(v(p), v(*a_m), v(*b_m)),
        Obstacle::Polygon { points_m } => {
            if point_in_polygon(p, points_m) {
                return 0.0;
            }
            let Some(last) = points_m.last() else {
                return f64::INFINITY;
            };
            let mut prev = v(*last);
            let mut best = f64::INFINITY;
            for q in points_m {
                let cur = v(*q);
                best = best.min(point_segment_distance(v(p), prev, cur));
                prev = cur;
            }
            best
        }
    }
}

fn v(p: [f64; 2]) -> V {
    V::new(p[0], p[1])
}

fn cross(a: V, b: V) -> f64 {
    a.x * b.y - a.y * b.x
}

fn signed_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| cross(v(pts[i]), v(pts[(i + 1) % n])))
        .sum::<f64>()
        / 2.0
}

fn point_segment_distance(p: V, a: V, b: V) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Even-odd crossing test: works for concave polygons of either winding.
fn point_in_polygon(p: [f64; 2], pts: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let Some(mut q) = pts.last() else {
        return false;
    };
    for r in pts {
        if (r[1] > p[1]) != (q[1] > p[1]) {
            let x = r[0] + (p[1] - r[1]) * (q[0] - r[0]) / (q[1] - r[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        q = r;
    }
    inside
}

/// Whether closed segments ab and cd share any point (crossing, touching or overlapping).
fn segments_touch(a: V, b: V, c: V, d: V) -> bool {
    let d1 = cross(d - c, a - c);
    let d2 = cross(d - c, b - c);
    let d3 = cross(b - a, c - a);
    let d4 = cross(b - a, d - a);
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    let on = |s: V, e: V, p: V| {
        p.x >= s.x.min(e.x) && p.x <= s.x.max(e.x) && p.y >= s.y.min(e.y) && p.y <= s.y.max(e.y)
    };
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// A uniform grid over a fixed set of obstacles. Each obstacle is listed in every cell its
/// AABB overlaps; the grid spans the union of all AABBs, so every obstacle lies inside
/// `bounds()` and a ray caster needs only walk the grid. Points and boxes outside the
/// grid are clamped to the border cells, so queries anywhere stay correct.
///
/// Queries take `&self` and allocate nothing: duplicates are skipped by the reference-point
/// rule (an obstacle is reported only from the cell holding the min corner of its overlap
/// with the query box), so no per-query scratch state is needed and the index is `Sync`.
#[derive(Debug, Clone)]
pub struct ObstacleIndex {
    obstacles: Vec<Obstacle>,
    aabbs: Vec<Aabb>,
    origin_m: [f64; 2],
    cell_m: f64,
    inv_cell: f64,
    dims: [usize; 2],
    /// CSR layout: obstacles of cell `k` are `items[starts[k]..starts[k + 1]]`.
    starts: Vec<usize>,
    items: Vec<usize>,
}

impl ObstacleIndex {
    /// Builds an index with a cell size chosen from the obstacles: about the median
    /// obstacle size, but no smaller than one cell per obstacle's share of the area.
    pub fn new(obstacles: Vec<Obstacle>) -> Result<Self, GeometryError> {
        validate_all(&obstacles)?;
        let cell_m = auto_cell_size(&obstacles);
        Self::build(obstacles, cell_m)
    }

    /// Builds an index with a given cell size (metres).
    pub fn with_cell_size(obstacles: Vec<Obstacle>, cell_m: f64) -> Result<Self, GeometryError> {
        validate_all(&obstacles)?;
        Self::build(obstacles, cell_m)
    }

    fn build(obstacles: Vec<Obstacle>, cell_m: f64) -> Result<Self, GeometryError> {
        if !(cell_m.is_finite() && cell_m > 0.0) {
            return Err(GeometryError::BadCellSize(cell_m));
        }
        let aabbs: Vec<Aabb> = obstacles.iter().map(Obstacle::aabb).collect();
        let bounds = aabbs
            .iter()
            .copied()
            .reduce(|a, b| a.union(&b))
            .unwrap_or(Aabb {
                min_m: [0.0; 2],
                max_m: [0.0; 2],
            });
        let cells_along =
            |axis: usize| ((bounds.max_m[axis] - bounds.min_m[axis]) / cell_m).floor() + 1.0;
        let (nx, ny) = (cells_along(0), cells_along(1));
        if nx * ny > MAX_CELL_ENTRIES as f64 {
            return Err(GeometryError::GridTooLarge((nx * ny) as u64));
        }
        let mut index = ObstacleIndex {
            obstacles,
            aabbs,
            origin_m: bounds.min_m,
            cell_m,
            inv_cell: 1.0 / cell_m,
            dims: [nx as usize, ny as usize],
            starts: Vec::new(),
            items: Vec::new(),
        };
        let ranges: Vec<[[usize; 2]; 2]> = (index.aabbs.iter())
            .map(|b| [index.cell_of(b.min_m), index.cell_of(b.max_m)])
            .collect();
        let entries: u64 = ranges
            .iter()
            .map(|[lo, hi]| ((hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1)) as u64)
            .sum();
        if entries > MAX_CELL_ENTRIES {
            return Err(GeometryError::GridTooLarge(entries));
        }
        // Counting sort into CSR: count per cell, prefix-sum, then fill.
        let n_cells = index.dims[0] * index.dims[1];
        let mut starts = vec![0usize; n_cells + 1];
        for_each_cell(&ranges, index.dims[0], |k, _| starts[k + 1] += 1);
        for k in 0..n_cells {
            starts[k + 1] += starts[k];
        }
        let mut fill = starts.clone();
        let mut items = vec![0usize; starts[n_cells]];
        for_each_cell(&ranges, index.dims[0], |k, i| {
            items[fill[k]] = i;
            fill[k] += 1;
        });
        index.starts = starts;
        index.items = items;
        Ok(index)
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Per-obstacle AABBs, in obstacle order.
    pub fn aabbs(&self) -> &[Aabb] {
        &self.aabbs
    }

    /// World position of the grid's min corner (corner of cell [0, 0]).
    pub fn origin_m(&self) -> [f64; 2] {
        self.origin_m
    }

    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Number of cells along x and y.
    pub fn dims(&self) -> [usize; 2] {
        self.dims
    }

    /// The area the grid covers; holds every obstacle.
    pub fn bounds(&self) -> Aabb {
        let max = |a: usize| self.origin_m[a] + self.dims[a] as f64 * self.cell_m;
        Aabb {
            min_m: self.origin_m,
            max_m: [max(0), max(1)],
        }
    }

    /// The cell holding `p`, clamped to the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> [usize; 2] {
        let axis = |a: usize| {
            let k = ((p[a] - self.origin_m[a]) * self.inv_cell).floor();
            let top = (self.dims[a] - 1) as f64;
            // NaN fails both tests and casts to 0.
            if k >= top {
                top as usize
            } else if k > 0.0 {
                k as usize
            } else {
                0
            }
        };
        [axis(0), axis(1)]
    }

    /// Indices of the obstacles whose AABB overlaps cell `[ix, iy]`; empty outside the grid.
    pub fn cell(&self, ix: usize, iy: usize) -> &[usize] {
        if ix >= self.dims[0] || iy >= self.dims[1] {
            return &[];
        }
        let k = iy * self.dims[0] + ix;
        &self.items[self.starts[k]..self.starts[k + 1]]
    }

    /// Calls `f` once for each obstacle whose AABB overlaps `area`.
    pub fn query(&self, area: &Aabb, mut f: impl FnMut(usize)) {
        self.find(area, |i| {
            f(i);
            false
        });
    }

    /// Like `query`, but stops at and returns the first obstacle for which `pred` is true.
    pub fn find(&self, area: &Aabb, mut pred: impl FnMut(usize) -> bool) -> Option<usize> {
        let [x0, y0] = self.cell_of(area.min_m);
        let [x1, y1] = self.cell_of(area.max_m);
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                for &i in self.cell(ix, iy) {
                    let b = &self.aabbs[i];
                    if !b.intersects(area) {
                        continue;
                    }
                    let corner = [area.min_m[0].max(b.min_m[0]), area.min_m[1].max(b.min_m[1])];
                    if self.cell_of(corner) == [ix, iy] && pred(i) {
                        return Some(i);
                    }
                }
            }
        }
        None
    }

    /// Index of an obstacle the footprint overlaps, if any (the first found, not the lowest).
    pub fn footprint_hits(&self, f: &Footprint) -> Option<usize> {
        let rect = Rect::new(f);
        self.find(&f.aabb().expanded(QUERY_SLACK_M), |i| {
            rect.intersects(&self.obstacles[i])
        })
    }

    /// Distance from `p` to the nearest obstacle, capped at `max_m` (0 when `max_m` <= 0).
    /// The cost grows with `max_m`; pass `f64::INFINITY` for an uncapped search.
    pub fn clearance(&self, p: [f64; 2], max_m: f64) -> f64 {
        let mut best = max_m.max(0.0);
        if best == 0.0 {
            return 0.0;
        }
        self.find(&Aabb::around(p, best), |i| {
            if self.aabbs[i].distance_to(p) < best {
                best = best.min(distance(&self.obstacles[i], p));
            }
            best == 0.0
        });
        best
    }
}

fn validate_all(obstacles: &[Obstacle]) -> Result<(), GeometryError> {
    for (index, o) in obstacles.iter().enumerate() {
        o.validate().map_err(|e| GeometryError::InvalidObstacle {
            index,
            source: Box::new(e),
        })?;
    }
    Ok(())
}

/// Calls `f(cell, obstacle)` for every cell in each obstacle's cell range.
fn for_each_cell(ranges: &[[[usize; 2]; 2]], nx: usize, mut f: impl FnMut(usize, usize)) {
    for (i, [lo, hi]) in ranges.iter().enumerate() {
        for iy in lo[1]..=hi[1] {
            for ix in lo[0]..=hi[0] {
                f(iy * nx + ix, i);
            }
        }
    }
}

fn auto_cell_size(obstacles: &[Obstacle]) -> f64 {
    if obstacles.is_empty() {
        return 1.0;
    }
    let aabbs: Vec<Aabb> = obstacles.iter().map(Obstacle::aabb).collect();
    let mut sizes: Vec<f64> = aabbs
        .iter()
        .map(|b| (b.max_m[0] - b.min_m[0]).max(b.max_m[1] - b.min_m[1]))
        .collect();
    let mid = sizes.len() / 2;
    let median = *sizes.select_nth_unstable_by(mid, f64::total_cmp).1;
    let Some(all) = aabbs.iter().copied().reduce(|a, b| a.union(&b)) else {
        return 1.0;
    };
    let (w, h) = (all.max_m[0] - all.min_m[0], all.max_m[1] - all.min_m[1]);
    let share = (w * h / obstacles.len() as f64).sqrt();
    let cell = median.max(share).max(w.max(h) / MAX_AUTO_DIM);
    if cell.is_finite() && cell > 0.0 {
        cell
    } else {
        1.0
    }
}

/// A seeded clutter of `n` obstacles in a `side_m` square, m: circles, star-shaped
/// (generally concave) polygons and long segments, for tests and benchmarks of
/// anything that works on obstacle fields (the same seed gives the same field).
pub fn random_obstacles(rng: &mut impl rand::Rng, n: usize, side_m: f64) -> Vec<Obstacle> {
    use rand::RngExt;
    use std::f64::consts::TAU;
    (0..n)
        .map(|_| {
            let c = [rng.random_range(0.0..side_m), rng.random_range(0.0..side_m)];
            match rng.random_range(0..3) {
                0 => Obstacle::circle(c[0], c[1], rng.random_range(0.2..4.0)),
                1 => {
                    let r = rng.random_range(0.5..6.0);
                    let k = rng.random_range(3..10usize);
                    let points_m = (0..k)
                        .map(|j| {
                            let a = TAU * (j as f64 + 0.8 * rng.random::<f64>()) / k as f64;
                            let rr = r * rng.random_range(0.3..1.0);
                            [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
                        })
                        .collect();
                    Obstacle::Polygon { points_m }
                }
                _ => {
                    let (len, a) = (rng.random_range(0.5..30.0), rng.random_range(0.0..TAU));
                    Obstacle::segment(c, [c[0] + len * a.cos(), c[1] + len * a.sin()])
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;
    use std::f64::consts::{FRAC_PI_2, PI};

    const EPS: f64 = 1e-6;

    /// Axis-aligned 4 x 2 rectangle at the origin.
    fn rect() -> Footprint {
        Footprint::new([0.0, 0.0], 0.0, 2.0, 1.0)
    }

    fn translated(o: &Obstacle, dx: f64, dy: f64) -> Obstacle {
        let t = |p: &[f64; 2]| [p[0] + dx, p[1] + dy];
        match o {
            Obstacle::Circle { center_m, radius_m } => {
                Obstacle::circle(center_m[0] + dx, center_m[1] + dy, *radius_m)
            }
            Obstacle::Polygon { points_m } => Obstacle::Polygon {
                points_m: points_m.iter().map(t).collect(),
            },
            Obstacle::Segment { a_m, b_m } => Obstacle::segment(t(a_m), t(b_m)),
        }
    }

    /// A U shape opening upward; its notch is x in (1, 3), y in (1, 4).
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
    fn rect_vs_circle() {
        let r = rect();
        assert!(
            r.intersects(&Obstacle::circle(3.0, 0.0, 1.0)),
            "touching the side"
        );
        assert!(!r.intersects(&Obstacle::circle(3.0 + EPS, 0.0, 1.0)));
        assert!(
            r.intersects(&Obstacle::circle(0.0, 2.0, 1.0)),
            "touching the top"
        );
        assert!(!r.intersects(&Obstacle::circle(0.0, 2.0 + EPS, 1.0)));
        // Corner: (2.75, 2) is exactly 1.25 from the corner (2, 1), in binary too.
        assert!(r.intersects(&Obstacle::circle(2.75, 2.0, 1.25)));
        assert!(!r.intersects(&Obstacle::circle(2.75, 2.0, 1.25 - EPS)));
        assert!(
            r.intersects(&Obstacle::circle(0.5, 0.2, 0.1)),
            "circle inside rectangle"
        );
        assert!(
            r.intersects(&Obstacle::circle(0.0, 0.0, 50.0)),
            "rectangle inside circle"
        );
        // Rotated 90 degrees: now 2 wide, 4 tall.
        let r90 = Footprint::new([0.0, 0.0], FRAC_PI_2, 2.0, 1.0);
        assert!(r90.intersects(&Obstacle::circle(0.0, 2.5, 0.5 + EPS)));
        assert!(!r90.intersects(&Obstacle::circle(2.0 + EPS, 0.0, 1.0)));
        assert!(!r90.intersects(&Obstacle::circle(1.5 + EPS, 0.0, 0.5)));
    }

    #[test]
    fn rect_vs_segment() {
        let r = rect();
        assert!(
            r.intersects(&Obstacle::segment([2.0, -5.0], [2.0, 5.0])),
            "touching the side"
        );
        assert!(!r.intersects(&Obstacle::segment([2.0 + EPS, -5.0], [2.0 + EPS, 5.0])));
        assert!(
            r.intersects(&Obstacle::segment([-5.0, 0.5], [5.0, 0.5])),
            "crossing through"
        );
        assert!(
            r.intersects(&Obstacle::segment([-0.5, 0.0], [0.5, 0.0])),
            "wholly inside"
        );
        // Diagonal line x + y = 3 touches the corner (2, 1).
        assert!(r.intersects(&Obstacle::segment([0.0, 3.0], [3.0, 0.0])));
        assert!(!r.intersects(&Obstacle::segment([0.0, 3.0 + EPS], [3.0 + EPS, 0.0])));
        // Its line would hit the rectangle, but the segment stops short.
        assert!(!r.intersects(&Obstacle::segment([3.0, 0.0], [2.0 + EPS, 0.0])));
        assert!(r.intersects(&Obstacle::segment([3.0, 0.0], [2.0, 0.0])));
        let r45 = Footprint::new([10.0, 10.0], PI / 4.0, 2.0, 1.0);
        assert!(r45.intersects(&Obstacle::segment([10.0, 0.0], [10.0, 20.0])));
        let reach = 3.0 / 2f64.sqrt(); // x extent of the rotated corner
        assert!(!r45.intersects(&Obstacle::segment(
            [10.0 + reach + EPS, 0.0],
            [10.0 + reach + EPS, 20.0]
        )));
        assert!(r45.intersects(&Obstacle::segment(
            [10.0 + reach - EPS, 0.0],
            [10.0 + reach - EPS, 20.0]
        )));
    }

    #[test]
    fn rect_vs_polygon() {
        let r = rect();
        let sq = Obstacle::polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!(
            r.intersects(&translated(&sq, 2.0, 0.0)),
            "touching the side"
        );
        assert!(!r.intersects(&translated(&sq, 2.0 + EPS, 0.0)));
        assert!(r.intersects(&translated(&sq, 2.0, 1.0)), "corner to corner");
        assert!(!r.intersects(&translated(&sq, 2.0 + EPS, 1.0 + EPS)));
        assert!(
            r.intersects(&translated(&sq, -0.5, -0.5)),
            "polygon inside rectangle"
        );
        let big = Obstacle::polygon(&[[-10.0, -10.0], [-10.0, 10.0], [10.0, 10.0], [10.0, -10.0]]);
        assert!(r.intersects(&big), "rectangle inside polygon (clockwise)");
    }

    #[test]
    fn rect_vs_concave_notch() {
        let u = u_shape();
        let small = |x, y| Footprint::new([x, y], 0.0, 0.4, 0.4);
        assert!(!small(2.0, 2.5).intersects(&u), "sits in the notch");
        assert!(small(2.0, 0.5).intersects(&u), "inside the base");
        assert!(small(0.5, 3.0).intersects(&u), "inside an arm");
        // Fits the notch width exactly: touches both arms.
        assert!(Footprint::new([2.0, 2.5], 0.0, 1.0, 0.5).intersects(&u));
        assert!(!Footprint::new([2.0, 2.5], 0.0, 1.0 - EPS, 0.5).intersects(&u));
        // Rests on the notch floor.
        assert!(Footprint::new([2.0, 1.5], 0.0, 0.5, 0.5).intersects(&u));
        assert!(!Footprint::new([2.0, 1.5 + EPS], 0.0, 0.5, 0.5).intersects(&u));
        // Long thin hull across the notch, above the arms: misses; lowered onto them: hits.
        assert!(!Footprint::new([2.0, 4.0 + EPS + 0.1], 0.0, 3.0, 0.1).intersects(&u));
        assert!(Footprint::new([2.0, 4.1], 0.0, 3.0, 0.1).intersects(&u));
    }

    #[test]
    fn bad_footprint_does_not_panic() {
        let odd = Footprint::new([0.0, 0.0], f64::NAN, -1.0, f64::NAN);
        for o in [
            Obstacle::circle(0.0, 0.0, 1.0),
            Obstacle::segment([0.0, 0.0], [1.0, 0.0]),
            u_shape(),
        ] {
            let _ = odd.intersects(&o);
        }
        let index = ObstacleIndex::new(vec![u_shape()]).unwrap();
        let _ = index.footprint_hits(&odd);
        let _ = index.clearance([f64::NAN, 0.0], f64::NAN);
    }

    #[test]
    fn distances() {
        assert_eq!(distance(&Obstacle::circle(0.0, 0.0, 1.0), [3.0, 4.0]), 4.0);
        assert_eq!(distance(&Obstacle::circle(0.0, 0.0, 1.0), [0.5, 0.0]), 0.0);
        let s = Obstacle::segment([0.0, 0.0], [4.0, 0.0]);
        assert_eq!(distance(&s, [2.0, 3.0]), 3.0);
        assert_eq!(distance(&s, [7.0, 4.0]), 5.0);
        let u = u_shape();
        assert_eq!(distance(&u, [2.0, 3.0]), 1.0, "notch centre to the arms");
        assert_eq!(distance(&u, [2.0, 1.25]), 0.25, "notch floor");
        assert_eq!(distance(&u, [0.5, 0.5]), 0.0, "inside");
        assert_eq!(distance(&u, [6.0, 2.0]), 2.0, "outside");
    }

    #[test]
    fn validation_errors() {
        assert!(Obstacle::circle(0.0, 0.0, 1.0).validate().is_ok());
        assert_eq!(
            Obstacle::circle(0.0, 0.0, -1.0).validate(),
            Err(GeometryError::BadRadius(-1.0))
        );
        assert!(matches!(
            Obstacle::circle(0.0, 0.0, f64::NAN).validate(),
            Err(GeometryError::BadRadius(_))
        ));
        assert!(matches!(
            Obstacle::circle(f64::NAN, 0.0, 1.0).validate(),
            Err(GeometryError::NonFinite(_))
        ));
        assert_eq!(
            Obstacle::polygon(&[[0.0, 0.0], [1.0, 0.0]]).validate(),
            Err(GeometryError::TooFewPoints(2))
        );
        assert_eq!(
            Obstacle::polygon(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).validate(),
            Err(GeometryError::ZeroArea)
        );
        assert!(matches!(
            Obstacle::polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).validate(),
            Err(GeometryError::RepeatedPoint(1, 2))
        ));
        let bowtie = Obstacle::polygon(&[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 1.0]]);
        assert!(matches!(
            bowtie.validate(),
            Err(GeometryError::SelfIntersecting(_, _))
        ));
        // A spike that folds back along its own edge.
        let fold = Obstacle::polygon(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
        assert!(matches!(
            fold.validate(),
            Err(GeometryError::SelfIntersecting(_, _))
        ));
        assert!(u_shape().validate().is_ok());
        assert_eq!(
            Obstacle::segment([1.0, 1.0], [1.0, 1.0]).validate(),
            Err(GeometryError::DegenerateSegment)
        );
        assert!(matches!(
            Obstacle::segment([1.0, f64::INFINITY], [1.0, 1.0]).validate(),
            Err(GeometryError::NonFinite(_))
        ));
        let err = ObstacleIndex::new(vec![Obstacle::circle(0.0, 0.0, 1.0), bowtie]).unwrap_err();
        assert!(matches!(
            err,
            GeometryError::InvalidObstacle { index: 1, .. }
        ));
        assert!(err.to_string().contains("obstacle 1"), "{err}");
        assert!(matches!(
            ObstacleIndex::with_cell_size(vec![], 0.0),
            Err(GeometryError::BadCellSize(_))
        ));
        assert!(matches!(
            ObstacleIndex::with_cell_size(vec![Obstacle::circle(0.0, 0.0, 1e4)], 1e-3),
            Err(GeometryError::GridTooLarge(_))
        ));
    }

    #[test]
    fn yaml_round_trip() {
        let yaml = "- {type: circle, center_m: [1, 2], radius_m: 0.5}\n\
                    - {type: polygon, points_m: [[0, 0], [1, 0], [0, 1]]}\n\
                    - {type: segment, a_m: [0, 0], b_m: [3.5, 0]}\n";
        let obs: Vec<Obstacle> = serde_yaml_ng::from_str(yaml).unwrap();
        assert_eq!(obs[0], Obstacle::circle(1.0, 2.0, 0.5));
        assert_eq!(obs[2], Obstacle::segment([0.0, 0.0], [3.5, 0.0]));
        let back: Vec<Obstacle> =
            serde_yaml_ng::from_str(&serde_yaml_ng::to_string(&obs).unwrap()).unwrap();
        assert_eq!(back, obs);
        let unknown = "{type: circle, center_m: [1, 2], radius_m: 0.5, colour: red}";
        assert!(serde_yaml_ng::from_str::<Obstacle>(unknown).is_err());
        assert!(serde_yaml_ng::from_str::<Obstacle>("{type: blob, center_m: [1, 2]}").is_err());
    }

    fn random_footprint(rng: &mut Pcg64Mcg, lo: f64, hi: f64) -> Footprint {
        Footprint::new(
            [rng.random_range(lo..hi), rng.random_range(lo..hi)],
            rng.random_range(-PI..PI),
            rng.random_range(0.1..5.0),
            rng.random_range(0.05..2.0),
        )
    }

    #[test]
    fn index_matches_brute_force() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let obstacles = random_obstacles(&mut rng, 2000, 400.0);
        for o in &obstacles {
            o.validate().unwrap();
        }
        for index in [
            ObstacleIndex::new(obstacles.clone()).unwrap(),
            ObstacleIndex::with_cell_size(obstacles.clone(), 3.0).unwrap(),
            ObstacleIndex::with_cell_size(obstacles.clone(), 1000.0).unwrap(),
        ] {
            let (mut hits, mut found) = (0, Vec::new());
            for _ in 0..10_000 {
                // Some footprints fall outside the grid, to exercise clamping.
                let f = random_footprint(&mut rng, -50.0, 450.0);
                let brute: Vec<usize> = (0..obstacles.len())
                    .filter(|&i| f.intersects(&obstacles[i]))
                    .collect();
                match index.footprint_hits(&f) {
                    Some(i) => assert!(brute.contains(&i), "{f:?} reported {i}, brute {brute:?}"),
                    None => assert!(brute.is_empty(), "{f:?} missed {brute:?}"),
                }
                hits += usize::from(!brute.is_empty());

                let area = f.aabb().expanded(rng.random_range(0.0..20.0));
                found.clear();
                index.query(&area, |i| found.push(i));
                let n = found.len();
                found.sort_unstable();
                found.dedup();
                assert_eq!(found.len(), n, "duplicates in query");
                let expect: Vec<usize> = (0..obstacles.len())
                    .filter(|&i| obstacles[i].aabb().intersects(&area))
                    .collect();
                assert_eq!(found, expect);
            }
            assert!(
                hits > 1000 && hits < 9000,
                "test should mix hits and misses: {hits}"
            );
        }
    }

    #[test]
    fn clearance_matches_brute_force() {
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let obstacles = random_obstacles(&mut rng, 2000, 400.0);
        let index = ObstacleIndex::new(obstacles.clone()).unwrap();
        for k in 0..5000 {
            let p = [
                rng.random_range(-50.0..450.0),
                rng.random_range(-50.0..450.0),
            ];
            let max_m = if k % 10 == 0 {
                f64::INFINITY
            } else {
                rng.random_range(0.0..30.0)
            };
            let brute = obstacles
                .iter()
                .map(|o| distance(o, p))
                .fold(max_m, f64::min);
            assert_eq!(index.clearance(p, max_m), brute, "at {p:?} capped {max_m}");
        }
        assert_eq!(index.clearance([0.0, 0.0], -1.0), 0.0);
        let empty = ObstacleIndex::new(vec![]).unwrap();
        assert_eq!(empty.clearance([1.0, 2.0], 5.0), 5.0);
        assert_eq!(empty.footprint_hits(&rect()), None);
    }

    #[test]
    fn grid_accessors_cover_every_obstacle() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let index = ObstacleIndex::new(random_obstacles(&mut rng, 300, 100.0)).unwrap();
        let [nx, ny] = index.dims();
        let bounds = index.bounds();
        assert_eq!(bounds.min_m, index.origin_m());
        let mut listed = vec![0usize; index.obstacles().len()];
        for iy in 0..ny {
            for ix in 0..nx {
                for &i in index.cell(ix, iy) {
                    listed[i] += 1;
                }
            }
        }
        for (i, b) in index.aabbs().iter().enumerate() {
            assert!(bounds.contains(b.min_m) && bounds.contains(b.max_m));
            let [lo, hi] = [index.cell_of(b.min_m), index.cell_of(b.max_m)];
            assert_eq!(listed[i], (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1));
        }
        assert!(index.cell(nx, 0).is_empty());
        assert_eq!(index.cell_of([-1e9, f64::NAN]), [0, 0]);
        assert_eq!(index.cell_of([1e9, 1e9]), [nx - 1, ny - 1]);
    }

    /// Prints footprint_hits cost; no assertion, timings on shared CI machines vary.
    #[test]
    fn footprint_hits_timing() {
        for n in [100, 10_000] {
            let mut rng = Pcg64Mcg::seed_from_u64(5);
            // Constant density: side grows with sqrt(n), about 1 obstacle per 400 m^2.
            let side = 20.0 * (n as f64).sqrt();
            let index = ObstacleIndex::new(random_obstacles(&mut rng, n, side)).unwrap();
            let feet: Vec<Footprint> = (0..100_000)
                .map(|_| {
                    Footprint::new(
                        [rng.random_range(0.0..side), rng.random_range(0.0..side)],
                        rng.random_range(-PI..PI),
                        0.75,
                        0.5,
                    )
                })
                .collect();
            let t = std::time::Instant::now();
            let hits = feet
                .iter()
                .filter(|f| index.footprint_hits(f).is_some())
                .count();
            let ns = t.elapsed().as_nanos() as f64 / feet.len() as f64;
            let t = std::time::Instant::now();
            let near: f64 = feet.iter().map(|f| index.clearance(f.center_m, 10.0)).sum();
            let ns_c = t.elapsed().as_nanos() as f64 / feet.len() as f64;
            println!(
                "{n} obstacles, cell {:.1} m, grid {:?}: footprint_hits {ns:.0} ns/query ({hits} hits), clearance(10 m) {ns_c:.0} ns/query (mean {:.2} m)",
                index.cell_m(),
                index.dims(),
                near / feet.len() as f64
            );
        }
    }
}
