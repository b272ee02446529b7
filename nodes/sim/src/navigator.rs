//! girona_sim's stand-in for COLA2's navigator (`interface:=cola2`): the estimate a
//! Girona 500 publishes as `cola2_msgs/NavSts` on `navigator/navigation`, made from the
//! DVL, AHRS and pressure readings girona_sim publishes (noisy when the scenario's
//! are). The position is dead-reckoned from the DVL velocity (held through dropouts
//! as policy_node holds it) and the AHRS heading, from the true start of the episode
//! (the GPS fix a vehicle takes at the surface before it dives); with no USBL or GPS
//! update it drifts as a submerged vehicle's does. Depth is the pressure sensor's,
//! altitude the DVL's range to the seabed (-1 where there is none or no bottom lock).
//! When the DVL velocity is lost past the hold, the body velocity reads NaN, so a
//! consumer fails safe on it as on dvl/twist.

use crate::frames;
use crate::simulator::Simulator;
use auv_geometry::reckoning::{DeadReckoning, Sample};
use auv_timing::dvl::DvlHold;
use nalgebra::{Vector2, Vector3};

/// WGS84 semi-major axis, m, and first eccentricity squared.
const WGS84_A_M: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// A geographic position, decimal degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatLon {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
}

impl LatLon {
    /// The point `north_m` and `east_m` from this one, on the local tangent plane (the
    /// WGS84 radii of curvature here: metres of error only kilometres away).
    pub fn offset(&self, north_m: f64, east_m: f64) -> LatLon {
        let phi = self.latitude_deg.to_radians();
        let w = 1.0 - WGS84_E2 * phi.sin().powi(2);
        let meridian = WGS84_A_M * (1.0 - WGS84_E2) / w.powf(1.5);
        let normal = WGS84_A_M / w.sqrt();
        LatLon {
            latitude_deg: self.latitude_deg + (north_m / meridian).to_degrees(),
            longitude_deg: self.longitude_deg + (east_m / (normal * phi.cos())).to_degrees(),
        }
    }
}

/// One navigation estimate, in COLA2's frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub time_ns: u64,
    pub origin: LatLon,
    pub global: LatLon,
    /// North, east, depth from the origin, m.
    pub position_ned_m: Vector3<f64>,
    /// Over the seabed, m; -1 unknown.
    pub altitude_m: f64,
    /// Forward, right, down, m/s; NaN while the DVL velocity is lost.
    pub velocity_frd_m_s: Vector3<f64>,
    /// Roll, pitch, yaw in NED, rad.
    pub orientation_rpy_rad: Vector3<f64>,
    /// Body FRD rates, rad/s.
    pub rates_frd_rad_s: Vector3<f64>,
    /// North, east, depth variances, m^2.
    pub position_variance_m2: Vector3<f64>,
    /// Roll, pitch, yaw variances, rad^2.
    pub orientation_variance_rad2: Vector3<f64>,
}

/// The navigator of one vehicle over the episodes of a run.
#[derive(Debug, Clone)]
pub struct Navigator {
    origin: LatLon,
    episode: Option<u32>,
    start_ne_m: Vector2<f64>,
    dvl: DvlHold,
    heave_m_s: f64,
    reckoning: DeadReckoning,
    depth_m: Option<f64>,
    /// White-noise growth of the horizontal position variance, m^2.
    drift_variance_m2: f64,
    last_ns: Option<u64>,
}

impl Navigator {
    /// A navigator whose NED frame has its origin at `origin`.
    pub fn new(origin: LatLon) -> Navigator {
        Navigator {
            origin,
            episode: None,
            start_ne_m: Vector2::zeros(),
            dvl: DvlHold::default(),
            heave_m_s: 0.0,
            reckoning: DeadReckoning::default(),
            depth_m: None,
            drift_variance_m2: 0.0,
            last_ns: None,
        }
    }

    /// Takes the simulator's current readings (once per state, in time order; a new
    /// episode starts the reckoning again at its true start) and returns the estimate.
    pub fn update(&mut self, sim: &Simulator) -> Estimate {
        let t = sim.time_ns();
        if self.episode != Some(sim.episode().id) {
            self.episode = Some(sim.episode().id);
            let p = frames::swap_enu_ned(&sim.position_enu());
            self.start_ne_m = Vector2::new(p.x, p.y);
            self.dvl.reset();
            self.reckoning.reset();
            self.depth_m = None;
            self.drift_variance_m2 = 0.0;
            self.last_ns = None;
        }
        let r = sim.navigation();
        let sensors = sim.navigation_sensors();
        let ping = r.dvl.map(|v| [v.x, v.y]);
        if let Some(v) = r.dvl {
            self.heave_m_s = v.z;
        }
        let heading_enu = frames::yaw_of(&r.ahrs.orientation);
        let velocity = self.dvl.velocity(t, ping).ok();
        let [surge, sway] = velocity.unwrap_or([0.0; 2]);
        let pose = self.reckoning.advance(
            t,
            Sample {
                surge_m_s: surge,
                sway_m_s: sway,
                heading_rad: heading_enu,
            },
        );
        let dt_s = self
            .last_ns
            .map_or(0.0, |l| t.saturating_sub(l) as f64 * 1e-9);
        self.last_ns = Some(t);
        if let Some(d) = sensors.dvl() {
            self.drift_variance_m2 += (d.config().noise_std_m_s * dt_s).powi(2);
        }
        let gravity = sim.scenario().vehicle.gravity_m_s2;
        let (depth_m, depth_variance) = match sensors.pressure() {
            Some(p) => {
                let c = p.config();
                if let Some(pa) = r.pressure_pa {
                    self.depth_m = Some(c.depth_of(pa, gravity));
                }
                let std_m = c.noise_std_pa / (c.water_density_kg_m3 * gravity);
                let depth = self.depth_m.unwrap_or(sim.state().position_ned_m.z);
                (depth, std_m.powi(2))
            }
            None => (sim.state().position_ned_m.z, 0.0),
        };
        let north = self.start_ne_m.x + pose.at_m[1];
        let east = self.start_ne_m.y + pose.at_m[0];
        let altitude_m = match (r.dvl, sim.altitude_m()) {
            (Some(_), Some(a)) => a,
            _ => -1.0,
        };
        let flu = Vector3::new(surge, sway, self.heave_m_s);
        let velocity_frd_m_s = match velocity {
            Some(_) => frames::swap_flu_frd(&flu),
            None => Vector3::repeat(f64::NAN),
        };
        let q_ned = frames::attitude_enu_to_ned(&r.ahrs.orientation);
        let (roll, pitch, yaw) = q_ned.euler_angles();
        let orientation_variance_rad2 = sensors.ahrs().map_or(Vector3::zeros(), |a| {
            Vector3::from(a.config().orientation_variance())
        });
        Estimate {
            time_ns: t,
            origin: self.origin,
            global: self.origin.offset(north, east),
            position_ned_m: Vector3::new(north, east, depth_m),
            altitude_m,
            velocity_frd_m_s,
            orientation_rpy_rad: Vector3::new(roll, pitch, yaw),
            rates_frd_rad_s: frames::swap_flu_frd(&r.ahrs.angular_velocity),
            position_variance_m2: Vector3::new(
                self.drift_variance_m2,
                self.drift_variance_m2,
                depth_variance,
            ),
            orientation_variance_rad2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_offset_of_a_nautical_mile_north_is_a_minute_of_latitude() {
        let o = LatLon {
            latitude_deg: 41.7781,
            longitude_deg: 3.0326,
        };
        let p = o.offset(1852.0, 0.0);
        // A nautical mile is about a minute of arc (1/60 degree) at mid latitudes.
        assert!(
            ((p.latitude_deg - o.latitude_deg) * 60.0 - 1.0).abs() < 0.01,
            "{p:?}"
        );
        assert_eq!(p.longitude_deg, o.longitude_deg);
        let e = o.offset(0.0, 1000.0);
        // Within the 0.3 % the ellipsoid's normal radius differs from the equator's.
        let sphere = (1000.0 / (6_378_137.0 * 41.7781f64.to_radians().cos())).to_degrees();
        let ratio = (e.longitude_deg - o.longitude_deg) / sphere;
        assert!(ratio < 1.0 && ratio > 0.995, "{e:?}");
    }
}
