//! Vehicle description files (YAML): rigid body, hydrodynamics, thrusters and hull.
//!
//! Body coordinates here are Fossen's FRD (x forward, y starboard, z down, origin at
//! the body origin); the ROS boundary converts to FLU in [`crate::frames`]. Another
//! vehicle is another file, not code.

use crate::SimError;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use serde::Deserialize;
use std::path::Path;

/// How the displaced volume is given: UWSim gives a sphere radius, other sources a
/// volume.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuoyancySpec {
    #[serde(default)]
    pub volume_m3: Option<f64>,
    #[serde(default)]
    pub sphere_radius_m: Option<f64>,
    pub water_density_kg_m3: f64,
}

impl BuoyancySpec {
    /// Displaced volume in m^3.
    pub fn volume_m3(&self) -> Result<f64, SimError> {
        match (self.volume_m3, self.sphere_radius_m) {
            (Some(v), None) => Ok(v),
            (None, Some(r)) => Ok(4.0 / 3.0 * std::f64::consts::PI * r.powi(3)),
            _ => Err(SimError::Vehicle(
                "buoyancy: give exactly one of volume_m3 and sphere_radius_m".into(),
            )),
        }
    }
}

/// One thruster: where it is, which way it pushes, and its propeller model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterSpec {
    pub name: String,
    /// Propeller position in body FRD, m.
    pub position_m: [f64; 3],
    /// Direction of the force for a positive setpoint, body FRD (normalised on load).
    pub direction: [f64; 3],
    /// Commanded propeller speed n per unit setpoint (setpoint in [-1, 1]), in the
    /// vehicle source's speed unit (UWSim: 1500 at full setpoint).
    pub setpoint_gain: f64,
    /// First-order lag of the propeller speed, s.
    pub time_constant_s: f64,
    /// Thrust = coefficient * |n| * n, N per (speed unit)^2.
    pub thrust_coefficient: f64,
}

/// The hull seen from above, for collisions: a rectangle centred on the body origin.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullSpec {
    pub length_m: f64,
    pub width_m: f64,
}

/// A vehicle file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    pub name: String,
    pub mass_kg: f64,
    /// Centre of gravity in body FRD, m.
    pub center_of_gravity_m: [f64; 3],
    /// Centre of buoyancy in body FRD, m.
    pub center_of_buoyancy_m: [f64; 3],
    /// Rigid-body inertia about the body origin, kg m^2.
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// Diagonal added mass (kg for surge, sway, heave; kg m^2 for roll, pitch, yaw).
    pub added_mass: [f64; 6],
    /// Linear damping, N/(m/s) and N m/(rad/s).
    pub linear_damping: [f64; 6],
    /// Quadratic damping, N/(m/s)^2 and N m/(rad/s)^2.
    pub quadratic_damping: [f64; 6],
    pub buoyancy: BuoyancySpec,
    pub gravity_m_s2: f64,
    pub hull: HullSpec,
    /// In the order of the thrusters/setpoints array.
    pub thrusters: Vec<ThrusterSpec>,
    /// Sensor mounts and intrinsics (`sonar`, `camera`), typed and validated by
    /// auv_sensors; kept here so a vehicle is one file.
    #[serde(default)]
    pub sensors: serde_yaml_ng::Mapping,
}

/// A validated vehicle in the form the dynamics use.
#[derive(Debug, Clone)]
pub struct Vehicle {
    pub name: String,
    pub mass_kg: f64,
    pub r_g: Vector3<f64>,
    pub r_b: Vector3<f64>,
    /// Rigid-body mass matrix M_RB about the body origin.
    pub m_rb: Matrix6<f64>,
    /// Added mass M_A.
    pub m_a: Matrix6<f64>,
    /// (M_RB + M_A)^-1.
    pub m_inv: Matrix6<f64>,
    pub d_lin: Vector6<f64>,
    pub d_quad: Vector6<f64>,
    /// Weight W = m g, N.
    pub weight_n: f64,
    /// Buoyancy B = rho g V, N.
    pub buoyancy_n: f64,
    pub gravity_m_s2: f64,
    pub hull: HullSpec,
    pub thrusters: Vec<ThrusterSpec>,
    pub sensors: serde_yaml_ng::Mapping,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

impl Vehicle {
    /// Loads and validates a vehicle file.
    pub fn load(path: &Path) -> Result<Vehicle, SimError> {
        let spec: VehicleSpec = crate::read_yaml(path)?;
        Vehicle::from_spec(spec).map_err(|e| SimError::File {
            path: path.to_owned(),
            error: Box::new(e),
        })
    }

    /// Validates a spec and builds the matrices.
    pub fn from_spec(spec: VehicleSpec) -> Result<Vehicle, SimError> {
        let bad = |what: String| Err(SimError::Vehicle(what));
        let finite = |name: &str, values: &[f64]| {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(SimError::Vehicle(format!("{name} must be finite")))
            }
        };
        finite("mass_kg", &[spec.mass_kg, spec.gravity_m_s2])?;
        finite("center_of_gravity_m", &spec.center_of_gravity_m)?;
        finite("center_of_buoyancy_m", &spec.center_of_buoyancy_m)?;
        finite("inertia_kg_m2", spec.inertia_kg_m2.as_flattened())?;
        finite("added_mass", &spec.added_mass)?;
        finite("linear_damping", &spec.linear_damping)?;
        finite("quadratic_damping", &spec.quadratic_damping)?;
        if spec.mass_kg <= 0.0 {
            return bad(format!("mass_kg must be positive, got {}", spec.mass_kg));
        }
        if spec.gravity_m_s2 <= 0.0 {
            return bad("gravity_m_s2 must be positive".into());
        }
        if spec.added_mass.iter().any(|&a| a < 0.0) {
            return bad("added_mass entries must be >= 0".into());
        }
        if spec
            .linear_damping
            .iter()
            .chain(&spec.quadratic_damping)
            .any(|&d| d < 0.0)
        {
            return bad("damping coefficients must be >= 0 (damping dissipates)".into());
        }
        let volume = spec.buoyancy.volume_m3()?;
        let rho = spec.buoyancy.water_density_kg_m3;
        if !(volume.is_finite() && volume > 0.0 && rho.is_finite() && rho > 0.0) {
            return bad("buoyancy volume and water density must be positive".into());
        }
        if !(spec.hull.length_m > 0.0 && spec.hull.width_m > 0.0) {
            return bad("hull length_m and width_m must be positive".into());
        }
        if spec.thrusters.is_empty() {
            return bad("a vehicle needs at least one thruster".into());
        }
        let mut thrusters = spec.thrusters;
        for t in &mut thrusters {
            let d = Vector3::from(t.direction);
            let ok = t.position_m.iter().all(|v| v.is_finite())
                && d.iter().all(|v| v.is_finite())
                && d.norm() > 1e-9
                && t.setpoint_gain.is_finite()
                && t.setpoint_gain > 0.0
                && t.time_constant_s.is_finite()
                && t.time_constant_s > 0.0
                && t.thrust_coefficient.is_finite()
                && t.thrust_coefficient > 0.0;
            if !ok {
                return bad(format!(
                    "thruster `{}`: position finite, direction non-zero, gain, time constant \
                     and thrust coefficient positive",
                    t.name
                ));
            }
            t.direction = d.normalize().into();
        }

        let m = spec.mass_kg;
        let r_g = Vector3::from(spec.center_of_gravity_m);
        let inertia = Matrix3::from_row_slice(spec.inertia_kg_m2.as_flattened());
        if (inertia - inertia.transpose()).abs().max() > 1e-9 {
            return bad("inertia_kg_m2 must be symmetric".into());
        }
        let mut m_rb = Matrix6::zeros();
        m_rb.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        m_rb.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-m * skew(&r_g)));
        m_rb.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(m * skew(&r_g)));
        m_rb.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        let m_a = Matrix6::from_diagonal(&Vector6::from(spec.added_mass));
        let m_total = m_rb + m_a;
        if m_total.cholesky().is_none() {
            return bad(
                "M_RB + M_A is not positive definite: check mass, inertia and centre of gravity"
                    .into(),
            );
        }
        let Some(m_inv) = m_total.try_inverse() else {
            return bad("M_RB + M_A is singular".into());
        };
        Ok(Vehicle {
            name: spec.name,
            mass_kg: m,
            r_g,
            r_b: Vector3::from(spec.center_of_buoyancy_m),
            m_rb,
            m_a,
            m_inv,
            d_lin: Vector6::from(spec.linear_damping),
            d_quad: Vector6::from(spec.quadratic_damping),
            weight_n: m * spec.gravity_m_s2,
            buoyancy_n: rho * spec.gravity_m_s2 * volume,
            gravity_m_s2: spec.gravity_m_s2,
            hull: spec.hull,
            thrusters,
            sensors: spec.sensors,
        })
    }
}
