//! An occupancy map of the sonar's echoes: the points the echoes came from, placed at
//! the pose they were heard at and remembered, and the surfaces a beam swept between
//! them.

use crate::contract::PlannerMeta;
use auv_geometry::Obstacle;
use auv_geometry::reckoning::Pose;

/// Radius of the obstacle an echo point stands for, m, and how far apart the kept
/// echo points are at least, m.
const ECHO_RADIUS_M: f64 = 0.25;
const ECHO_SPACING_M: f64 = 0.5;

/// Two echoes of one beam on consecutive steps this close are taken for one surface
/// swept, and the segment between them as an obstacle, m: a thin pipe met at a shallow
/// angle gives echoes metres apart along it, and the gaps between them let the path
/// through. On three validation hundreds of generated mazes (not the held-out ones)
/// the onboard pilot finished 88, 90 and 86 % with 3 m against 83, 90 and 82 %
/// without; 1.5 m gave 86 and 89 %. Joining any two echoes within 3 m (not only a
/// beam's sweep) also walls off passable gaps: 9 % timeouts on one hundred.
const SWEEP_LINK_M: f64 = 3.0;

/// The echoes heard so far.
#[derive(Debug, Clone)]
pub struct EchoMap {
    /// The sonar's origin in body FLU x-y, m.
    mount_m: [f64; 2],
    /// Each beam's centre ray in body FLU x-y, a unit vector.
    rays: Vec<[f64; 2]>,
    echo_max_m: f64,
    /// The echo points kept, x-y in the map's frame, m.
    echoes: Vec<[f64; 2]>,
    /// Segments joining the echoes one beam gave on consecutive steps, m.
    links: Vec<([f64; 2], [f64; 2])>,
    /// Each beam's echo point of the last step, if it had one.
    sweeps: Vec<Option<[f64; 2]>>,
}

impl EchoMap {
    pub fn new(meta: &PlannerMeta) -> EchoMap {
        EchoMap {
            mount_m: meta.sonar_mount_flu_m,
            rays: (meta.beam_bearings_deg.iter())
                .map(|b| {
                    let (s, c) = b.to_radians().sin_cos();
                    [c, s]
                })
                .collect(),
            echo_max_m: meta.echo_max_m,
            echoes: Vec::new(),
            links: Vec::new(),
            sweeps: vec![None; meta.beam_bearings_deg.len()],
        }
    }

    /// Forgets everything heard (a new episode).
    pub fn clear(&mut self) {
        self.echoes.clear();
        self.links.clear();
        self.sweeps.fill(None);
    }

    /// Where each beam's echo came from, as (beam index, x-y m), for a vehicle at
    /// `pose` that read `ranges` (one per beam): along the beam's centre ray, at the
    /// range. A range at or past the echo limit, or not finite, gives none.
    pub fn echo_points<'a>(
        &'a self,
        pose: Pose,
        ranges: &'a [f32],
    ) -> impl Iterator<Item = (usize, [f64; 2])> + 'a {
        let (s, c) = pose.heading_rad.sin_cos();
        let [mx, my] = self.mount_m;
        let [x, y] = pose.at_m;
        let origin = [x + c * mx - s * my, y + s * mx + c * my];
        (self.rays.iter().zip(ranges).enumerate())
            .map(|(beam, (ray, &r))| (beam, ray, f64::from(r)))
            .filter(move |(_, _, r)| r.is_finite() && *r < self.echo_max_m)
            .map(move |(beam, &[dx, dy], r)| {
                let at = [
                    origin[0] + r * (c * dx - s * dy),
                    origin[1] + r * (s * dx + c * dy),
                ];
                (beam, at)
            })
    }

    /// Takes one scan heard at `pose`; returns whether anything new is known.
    pub fn look(&mut self, pose: Pose, ranges: &[f32]) -> bool {
        let echoes: Vec<(usize, [f64; 2])> = self.echo_points(pose, ranges).collect();
        let mut new = false;
        let mut last = vec![None; self.sweeps.len()];
        for (beam, e) in echoes {
            if let Some(prev) = self.sweeps[beam]
                && apart(prev, e) < SWEEP_LINK_M
                && prev != e
            {
                self.links.push((prev, e));
                new = true;
            }
            last[beam] = Some(e);
            if self.echoes.iter().all(|k| apart(*k, e) >= ECHO_SPACING_M) {
                self.echoes.push(e);
                new = true;
            }
        }
        self.sweeps = last;
        new
    }

    /// What the map knows as obstacles: a small circle per echo point, a segment per
    /// swept surface.
    pub fn obstacles(&self) -> Vec<Obstacle> {
        (self.echoes.iter())
            .map(|e| Obstacle::circle(e[0], e[1], ECHO_RADIUS_M))
            .chain((self.links.iter()).map(|l| Obstacle::Segment { a_m: l.0, b_m: l.1 }))
            .collect()
    }
}

/// The distance between two points, m.
pub fn apart(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta() -> PlannerMeta {
        PlannerMeta {
            sonar_mount_flu_m: [1.0, 0.0],
            beam_bearings_deg: vec![-90.0, 0.0, 90.0],
            echo_max_m: 9.0,
            beacon_range_std_m: 0.0,
            beacon_bearing_std_deg: 0.0,
        }
    }

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        apart(a, b) < 1e-9
    }

    #[test]
    fn echoes_lie_along_the_beams_from_the_mount() {
        let map = EchoMap::new(&meta());
        // At (10, 0) heading north: the mount is at (10, 1); beam 0 looks east,
        // beam 1 north, beam 2 west. Beam 1 reads nothing, beam 2 is not finite.
        let pose = Pose {
            at_m: [10.0, 0.0],
            heading_rad: std::f64::consts::FRAC_PI_2,
        };
        let e: Vec<_> = map.echo_points(pose, &[2.0, 9.5, f32::NAN]).collect();
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].0, 0);
        assert!(close(e[0].1, [12.0, 1.0]), "{e:?}");
    }

    #[test]
    fn a_beam_sweeping_a_surface_links_its_echoes() {
        let mut map = EchoMap::new(&meta());
        let at = |x: f64| Pose {
            at_m: [x, 0.0],
            heading_rad: 0.0,
        };
        // Beam 0 (starboard) reads a wall 3 m off while the vehicle moves 1 m, then
        // 2 m on (past the link length), then nothing.
        assert!(map.look(at(0.0), &[3.0, 9.0, 9.0]));
        assert!(map.look(at(1.0), &[3.0, 9.0, 9.0]));
        assert!(map.look(at(5.0), &[3.0, 9.0, 9.0]));
        assert!(!map.look(at(5.0), &[9.0, 9.0, 9.0]));
        let obstacles = map.obstacles();
        let segments: Vec<_> = (obstacles.iter())
            .filter_map(|o| match o {
                Obstacle::Segment { a_m, b_m } => Some((*a_m, *b_m)),
                _ => None,
            })
            .collect();
        assert_eq!(obstacles.len(), 4, "{obstacles:?}");
        assert_eq!(segments.len(), 1);
        assert!(close(segments[0].0, [1.0, -3.0]) && close(segments[0].1, [2.0, -3.0]));
        map.clear();
        assert!(map.obstacles().is_empty());
    }
}
