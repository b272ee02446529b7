//! What a vehicle can know of where it is and where its waypoint lies from its own
//! sensors: a dead-reckoned position (the DVL's body velocities rotated by the IMU's
//! heading and integrated) and the waypoint located from the beacon's range-and-bearing
//! fixes in that frame. No absolute position enters either. The onboard pilot
//! ([`crate::pilot::Sight::Onboard`]) plans on them.

use auv_policy::Motion;

/// A position in the dead-reckoning frame (world-aligned axes, since the IMU heading
/// is absolute; origin where the episode started), m, and the heading, rad (ENU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub at_m: [f64; 2],
    pub heading_rad: f64,
}

/// A body-frame (FLU) x-y vector in the frame, for a vehicle heading `heading_rad`.
fn to_frame(heading_rad: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = heading_rad.sin_cos();
    [v[0] * c - v[1] * s, v[0] * s + v[1] * c]
}

/// The velocity over ground in the frame: body surge and sway rotated by the heading, m/s.
fn ground_velocity(m: &Motion) -> [f64; 2] {
    to_frame(m.heading_rad, [m.surge_m_s, m.sway_m_s])
}

/// Trapezoidal integration of the motion samples, one per control step.
#[derive(Debug, Clone, Default)]
pub struct DeadReckoning {
    /// The last sample: its time, ns, motion and the position reckoned for it.
    last: Option<(u64, Motion, [f64; 2])>,
}

impl DeadReckoning {
    /// Starts again at the origin.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Takes the motion sampled at `time_ns` (after every earlier sample) and returns
    /// the pose reckoned for it.
    pub fn advance(&mut self, time_ns: u64, motion: Motion) -> Pose {
        let at_m = match self.last {
            None => [0.0; 2],
            Some((t0, m0, p0)) => {
                let dt = time_ns.saturating_sub(t0) as f64 * 1e-9;
                let (v0, v1) = (ground_velocity(&m0), ground_velocity(&motion));
                [
                    p0[0] + 0.5 * (v0[0] + v1[0]) * dt,
                    p0[1] + 0.5 * (v0[1] + v1[1]) * dt,
                ]
            }
        };
        self.last = Some((time_ns, motion, at_m));
        Pose {
            at_m,
            heading_rad: motion.heading_rad,
        }
    }
}

/// The waypoint's position from the beacon's fixes: each fix (body FLU x-y, m) placed
/// from the pose it was taken at, averaged with weights that fall with the square of
/// its expected error (a bearing error grows with the range).
#[derive(Debug, Clone)]
pub struct BeaconGoal {
    range_std_m: f64,
    bearing_std_rad: f64,
    sum_w: f64,
    sum_wp: [f64; 2],
}

impl BeaconGoal {
    /// For a receiver with these Gaussian range and bearing errors, m and deg.
    pub fn new(range_std_m: f64, bearing_std_deg: f64) -> BeaconGoal {
        BeaconGoal {
            // Floors keep a noiseless receiver's weights finite.
            range_std_m: range_std_m.max(0.01),
            bearing_std_rad: bearing_std_deg.to_radians().max(1e-3),
            sum_w: 0.0,
            sum_wp: [0.0; 2],
        }
    }

    /// Forgets the fixes (a new waypoint is tracked).
    pub fn reset(&mut self) {
        self.sum_w = 0.0;
        self.sum_wp = [0.0; 2];
    }

    /// A fix taken at `from`.
    pub fn add(&mut self, from: Pose, fix: [f64; 2]) {
        let d = to_frame(from.heading_rad, fix);
        let p = [from.at_m[0] + d[0], from.at_m[1] + d[1]];
        let r = fix[0].hypot(fix[1]);
        let w = 1.0 / (self.range_std_m.powi(2) + (r * self.bearing_std_rad).powi(2));
        self.sum_w += w;
        self.sum_wp = [self.sum_wp[0] + w * p[0], self.sum_wp[1] + w * p[1]];
    }

    /// The estimate, once there has been a fix.
    pub fn estimate_m(&self) -> Option<[f64; 2]> {
        (self.sum_w > 0.0).then(|| [self.sum_wp[0] / self.sum_w, self.sum_wp[1] / self.sum_w])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(surge: f64, sway: f64, heading: f64) -> Motion {
        Motion {
            surge_m_s: surge,
            sway_m_s: sway,
            yaw_rate_rad_s: 0.0,
            heading_rad: heading,
        }
    }

    #[test]
    fn dead_reckoning_integrates_the_ground_velocity_by_trapezoids() {
        let mut dr = DeadReckoning::default();
        let north = std::f64::consts::FRAC_PI_2;
        assert_eq!(dr.advance(0, motion(1.0, 0.0, north)).at_m, [0.0, 0.0]);
        // 1 m/s surge heading north for 2 s; then sway 0.5 m/s to port (west) ramps in.
        let p = dr.advance(2_000_000_000, motion(1.0, 0.0, north)).at_m;
        assert!((p[0]).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12, "{p:?}");
        let p = dr.advance(3_000_000_000, motion(1.0, 0.5, north)).at_m;
        assert!(
            (p[0] + 0.25).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12,
            "{p:?}"
        );
        dr.reset();
        assert_eq!(dr.advance(5, motion(1.0, 0.0, 0.0)).at_m, [0.0, 0.0]);
    }

    #[test]
    fn the_beacon_goal_weights_near_fixes_over_far_ones() {
        let mut goal = BeaconGoal::new(0.1, 2.0);
        assert_eq!(goal.estimate_m(), None);
        let east = Pose {
            at_m: [10.0, 0.0],
            heading_rad: 0.0,
        };
        // A far fix 5 m off to port, then a near one on the mark: the near one wins.
        goal.add(east, [100.0, 5.0]);
        let at = |x: f64, heading_rad: f64| Pose {
            at_m: [x, 0.0],
            heading_rad,
        };
        // From 105 m east facing west, the pinger 3 m ahead: at x = 102.
        goal.add(at(105.0, std::f64::consts::PI), [3.0, 0.0]);
        let [x, y] = goal.estimate_m().unwrap();
        assert!((x - 102.0).abs() < 0.05 && y.abs() < 0.05, "{x} {y}");
        goal.reset();
        assert_eq!(goal.estimate_m(), None);
    }
}
