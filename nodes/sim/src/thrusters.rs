//! Thrusters: setpoint -> propeller speed (first-order lag) -> thrust -> body wrench.
//!
//! The lag is integrated exactly (the setpoint is held over a control period), so RK4
//! sees the thrust as a known function of time inside a step and keeps its order.

use crate::vehicle::ThrusterSpec;
use nalgebra::{Dyn, OMatrix, U6, Vector3, Vector6};

/// Every thruster of a vehicle, with the allocation matrix built from their positions
/// and directions.
#[derive(Debug, Clone)]
pub struct ThrusterBank {
    specs: Vec<ThrusterSpec>,
    /// Column i: the body wrench (force; moment about the origin) of 1 N from thruster i.
    allocation: OMatrix<f64, U6, Dyn>,
    /// Propeller speeds now.
    speed: Vec<f64>,
    /// Commanded propeller speeds (gain * clipped setpoint).
    target: Vec<f64>,
    /// exp(-h / tau) and exp(-h / (2 tau)) per thruster for the step h they were made
    /// for.
    decay: Vec<(f64, f64)>,
    decay_step_s: f64,
}

impl ThrusterBank {
    pub fn new(specs: &[ThrusterSpec]) -> ThrusterBank {
        let mut allocation = OMatrix::<f64, U6, Dyn>::zeros(specs.len());
        for (i, t) in specs.iter().enumerate() {
            let d = Vector3::from(t.direction);
            let r = Vector3::from(t.position_m);
            let m = r.cross(&d);
            allocation.set_column(i, &Vector6::new(d.x, d.y, d.z, m.x, m.y, m.z));
        }
        let n = specs.len();
        ThrusterBank {
            specs: specs.to_vec(),
            allocation,
            speed: vec![0.0; n],
            target: vec![0.0; n],
            decay: vec![(0.0, 0.0); n],
            decay_step_s: f64::NAN,
        }
    }

    pub fn len(&self) -> usize {
        self.specs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    pub fn specs(&self) -> &[ThrusterSpec] {
        &self.specs
    }

    /// The allocation matrix B (6 x N): tau = B f.
    pub fn allocation(&self) -> &OMatrix<f64, U6, Dyn> {
        &self.allocation
    }

    /// Sets the commanded speeds from setpoints, each clipped to [-1, 1]. The caller has
    /// checked the length and finiteness.
    pub fn command(&mut self, setpoints: &[f64]) {
        for ((target, spec), &s) in self.target.iter_mut().zip(&self.specs).zip(setpoints) {
            *target = spec.setpoint_gain * s.clamp(-1.0, 1.0);
        }
    }

    /// Propeller speeds now.
    pub fn speeds(&self) -> &[f64] {
        &self.speed
    }

    /// Stops every propeller at once (episode reset).
    pub fn reset(&mut self) {
        self.speed.fill(0.0);
        self.target.fill(0.0);
    }

    /// Body wrench (FRD, about the origin) at the start, middle and end of a step of
    /// `h` seconds, then advances the propeller speeds by `h`.
    pub fn step_wrenches(&mut self, h: f64) -> [Vector6<f64>; 3] {
        if h != self.decay_step_s {
            for (decay, spec) in self.decay.iter_mut().zip(&self.specs) {
                *decay = (
                    (-h / spec.time_constant_s).exp(),
                    (-h / (2.0 * spec.time_constant_s)).exp(),
                );
            }
            self.decay_step_s = h;
        }
        let mut wrenches = [Vector6::zeros(); 3];
        for i in 0..self.specs.len() {
            let ct = self.specs[i].thrust_coefficient;
            let (full, half) = self.decay[i];
            let (n0, target) = (self.speed[i], self.target[i]);
            let at = |a: f64| target + (n0 - target) * a;
            let speeds = [n0, at(half), at(full)];
            let column = self.allocation.column(i);
            for (w, n) in wrenches.iter_mut().zip(speeds) {
                *w += column * (ct * n.abs() * n);
            }
            self.speed[i] = speeds[2];
        }
        wrenches
    }

    /// Thrust of each thruster now, N.
    pub fn thrusts_n(&self) -> Vec<f64> {
        self.speed
            .iter()
            .zip(&self.specs)
            .map(|(n, s)| s.thrust_coefficient * n.abs() * n)
            .collect()
    }
}
