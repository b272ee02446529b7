//! The world of one episode: an obstacle field with waypoints, or a seabed with a
//! pipeline. Built from the scenario's [`WorldSpec`] and the episode seed (a generated
//! maze is new every episode).

use crate::SimError;
use crate::geometry::{Obstacle, ObstacleIndex};
use crate::maze;
use crate::scenario::{PipeSpec, WorldSpec};
use nalgebra::Vector2;

/// An obstacle field with waypoints to visit in order.
#[derive(Debug, Clone)]
pub struct ObstacleField {
    pub index: ObstacleIndex,
    /// Waypoints (x, y) in world ENU, m.
    pub waypoints_m: Vec<[f64; 2]>,
    pub arrival_radius_m: f64,
}

impl ObstacleField {
    /// Whether a vehicle at `xy` (world ENU, m) has reached waypoint `target`: the
    /// simulator's rule, also followed by sensor nodes that must switch targets on the
    /// very pose the simulator does.
    pub fn arrived(&self, target: usize, xy: [f64; 2]) -> bool {
        let w = self.waypoints_m[target];
        ((xy[0] - w[0]).powi(2) + (xy[1] - w[1]).powi(2)).sqrt() <= self.arrival_radius_m
    }
}

/// A pipeline lying on a flat seabed.
#[derive(Debug, Clone)]
pub struct PipelineField {
    pub seabed_depth_m: f64,
    pub pipe: PipeSpec,
}

/// Where a point is relative to a pipeline's centre line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipeRelation {
    /// Distance along the pipe from its first point to the closest point, m.
    pub along_m: f64,
    /// Horizontal distance to the centre line, m.
    pub distance_m: f64,
    /// Distance beyond the last point along the last segment, where that point is
    /// the closest of the pipe (0 elsewhere), m.
    pub past_end_m: f64,
    /// Direction of the closest segment, from its first point to its second (ENU yaw,
    /// rad): the heading that follows the pipe.
    pub direction_rad: f64,
}

impl PipelineField {
    /// Total centre-line length, m.
    pub fn length_m(&self) -> f64 {
        self.pipe
            .points_m
            .windows(2)
            .map(|w| (Vector2::from(w[1]) - Vector2::from(w[0])).norm())
            .sum()
    }

    /// The point (x, y) relative to the centre line.
    pub fn relate(&self, p: [f64; 2]) -> PipeRelation {
        let p = Vector2::from(p);
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let mut start_along = 0.0;
        let mut past_end_m = 0.0;
        let n = self.pipe.points_m.len();
        for (k, w) in self.pipe.points_m.windows(2).enumerate() {
            let (a, b) = (Vector2::from(w[0]), Vector2::from(w[1]));
            let ab = b - a;
            let len = ab.norm();
            let t = (p - a).dot(&ab) / (len * len);
            let closest = a + ab * t.clamp(0.0, 1.0);
            let d = (p - closest).norm();
            // Past the end only where the last point is the closest one: a pipe that
            // bends back has points beyond its last segment's line that are not.
            let last = k + 2 == n;
            if d < best.0 || (last && d <= best.0) {
                best = (d, start_along + len * t.clamp(0.0, 1.0), ab.y.atan2(ab.x));
                past_end_m = if last {
                    ((t - 1.0) * len).max(0.0)
                } else {
                    0.0
                };
            }
            start_along += len;
        }
        PipeRelation {
            along_m: best.1,
            distance_m: best.0,
            past_end_m,
            direction_rad: best.2,
        }
    }
}

/// The seed of episode `episode_id` of a simulator started with `seed` (the
/// `seed` parameter of girona_sim): what sensor nodes and reports rebuild the
/// episode's world from.
pub fn episode_seed(seed: u64, episode_id: u32) -> u64 {
    seed.wrapping_add(u64::from(episode_id))
}

/// The seeds an episode seed expands to, one stream per random part.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeSeeds {
    pub world: u64,
    pub current: u64,
    /// Start-pose jitter, sensor noise and appearance draw from here onwards.
    pub rest: u64,
    /// Vehicle parameter randomisation (drawn after the others, so adding it changed
    /// none of them).
    pub vehicle: u64,
    /// Navigation sensor errors (drawn last, for the same reason).
    pub navigation: u64,
}

impl EpisodeSeeds {
    pub fn new(episode_seed: u64) -> EpisodeSeeds {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(episode_seed);
        EpisodeSeeds {
            world: rng.random(),
            current: rng.random(),
            rest: rng.random(),
            vehicle: rng.random(),
            navigation: rng.random(),
        }
    }
}

/// The world of one episode.
#[derive(Debug, Clone)]
pub enum World {
    Obstacles(ObstacleField),
    Pipeline(PipelineField),
}

/// A world plus the start pose a generated maze chose.
pub struct Layout {
    pub world: World,
    /// (x, y) m and ENU yaw rad, when the world chose them.
    pub start: Option<([f64; 2], f64)>,
}

impl World {
    /// The world of the episode seeded `episode_seed`, exactly as
    /// [`crate::Simulator::reset`] builds it (sensor nodes rebuild it on RESET).
    pub fn for_episode(spec: &WorldSpec, episode_seed: u64) -> Result<Layout, SimError> {
        World::build(spec, EpisodeSeeds::new(episode_seed).world)
    }

    /// The world for a world seed.
    fn build(spec: &WorldSpec, seed: u64) -> Result<Layout, SimError> {
        let field = |obstacles: Vec<Obstacle>, waypoints_m, arrival_radius_m| {
            Ok::<_, SimError>(World::Obstacles(ObstacleField {
                index: ObstacleIndex::new(obstacles)
                    .map_err(|e| SimError::Scenario(format!("world obstacles: {e}")))?,
                waypoints_m,
                arrival_radius_m,
            }))
        };
        Ok(match spec {
            WorldSpec::Maze {
                obstacles,
                waypoints_m,
                arrival_radius_m,
            } => Layout {
                world: field(obstacles.clone(), waypoints_m.clone(), *arrival_radius_m)?,
                start: None,
            },
            WorldSpec::GeneratedMaze {
                generator,
                arrival_radius_m,
            } => {
                let m = maze::generate(generator, seed).map_err(|e| {
                    SimError::Scenario(format!("maze generator (seed {seed}): {e}"))
                })?;
                Layout {
                    world: field(m.obstacles, m.waypoints, *arrival_radius_m)?,
                    start: Some((m.start_m, m.start_heading_rad)),
                }
            }
            WorldSpec::Pipeline {
                seabed_depth_m,
                pipe,
            } => Layout {
                world: World::Pipeline(PipelineField {
                    seabed_depth_m: *seabed_depth_m,
                    pipe: pipe.clone(),
                }),
                start: None,
            },
            WorldSpec::GeneratedPipeline {
                seabed_depth_m,
                generator,
            } => Layout {
                world: World::Pipeline(PipelineField {
                    seabed_depth_m: *seabed_depth_m,
                    pipe: crate::pipe_gen::generate(generator, seed),
                }),
                start: None,
            },
        })
    }

    /// The waypoints of an obstacle field (none for a pipeline).
    pub fn waypoints(&self) -> &[[f64; 2]] {
        match self {
            World::Obstacles(f) => &f.waypoints_m,
            World::Pipeline(_) => &[],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pipe(points: Vec<[f64; 2]>) -> PipelineField {
        PipelineField {
            seabed_depth_m: 10.0,
            pipe: PipeSpec {
                points_m: points,
                diameter_m: 0.5,
                color_rgb: [0.8, 0.6, 0.1],
                burial_fraction: 0.0,
            },
        }
    }

    #[test]
    fn relation_to_a_bent_pipe() {
        let f = pipe(vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]);
        assert_eq!(f.length_m(), 20.0);
        let r = f.relate([4.0, 1.5]);
        assert_eq!((r.along_m, r.distance_m, r.past_end_m), (4.0, 1.5, 0.0));
        let r = f.relate([11.0, 5.0]);
        assert_eq!((r.along_m, r.distance_m), (15.0, 1.0));
        let r = f.relate([10.0, 12.0]);
        assert_eq!((r.along_m, r.distance_m), (20.0, 2.0));
        assert!((r.past_end_m - 2.0).abs() < 1e-12);
        assert_eq!(r.direction_rad, std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn a_pipe_that_bends_back_is_not_past_its_end_at_its_start() {
        // A U: the start (0, 0) lies beyond the last segment's line (x decreasing
        // from 10 to 5) but the closest point is the first segment's.
        let f = pipe(vec![[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [5.0, 4.0]]);
        let r = f.relate([0.5, 0.2]);
        assert_eq!((r.past_end_m, r.direction_rad), (0.0, 0.0));
        let r = f.relate([3.0, 4.0]);
        assert_eq!(r.distance_m, 2.0);
        assert!((r.past_end_m - 2.0).abs() < 1e-12);
    }
}
