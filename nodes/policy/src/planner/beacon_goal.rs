//! Where the waypoint lies in the dead-reckoning frame, from the beacon's
//! range-and-bearing fixes.

use auv_geometry::reckoning::{Pose, to_frame};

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
