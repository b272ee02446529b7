//! Where the vehicle is from its own sensors: the DVL's body velocities rotated by the
//! IMU's heading and integrated. No absolute position enters. The vehicle-side
//! planner reckons with it, and girona_sim's stand-in for COLA2's navigator.

/// A position in the dead-reckoning frame (world-aligned axes, since the IMU heading
/// is absolute; origin where the episode started), m, and the heading, rad (ENU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub at_m: [f64; 2],
    pub heading_rad: f64,
}

/// A body-frame (FLU) x-y vector in the frame, for a vehicle heading `heading_rad`.
pub fn to_frame(heading_rad: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = heading_rad.sin_cos();
    [v[0] * c - v[1] * s, v[0] * s + v[1] * c]
}

/// One velocity sample: body surge and sway (FLU), m/s, and the heading, rad (ENU).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub surge_m_s: f64,
    pub sway_m_s: f64,
    pub heading_rad: f64,
}

impl Sample {
    /// The velocity over ground in the frame, m/s.
    fn ground_velocity(&self) -> [f64; 2] {
        to_frame(self.heading_rad, [self.surge_m_s, self.sway_m_s])
    }
}

/// Trapezoidal integration of the motion samples, one per control step.
#[derive(Debug, Clone, Default)]
pub struct DeadReckoning {
    /// The last sample: its time, ns, and the position reckoned for it.
    last: Option<(u64, Sample, [f64; 2])>,
}

impl DeadReckoning {
    /// Starts again at the origin.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Takes the velocity sampled at `time_ns` (after every earlier sample) and
    /// returns the pose reckoned for it.
    pub fn advance(&mut self, time_ns: u64, motion: Sample) -> Pose {
        let at_m = match self.last {
            None => [0.0; 2],
            Some((t0, m0, p0)) => {
                let dt = time_ns.saturating_sub(t0) as f64 * 1e-9;
                let (v0, v1) = (m0.ground_velocity(), motion.ground_velocity());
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

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(surge: f64, sway: f64, heading: f64) -> Sample {
        Sample {
            surge_m_s: surge,
            sway_m_s: sway,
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
}
