//! Scenario and vehicle YAML, as girona_sim, the sensor nodes and the trainer load
//! them: parsed, validated and, when accepted, simulated for a few control steps at
//! full thrust, so values that validate but break the physics or the world's
//! generation show up here rather than on the vehicle.

use auv_sim::scenario::ScenarioSpec;
use auv_sim::vehicle::VehicleSpec;
use auv_sim::{Command, Scenario, Simulator, Vehicle};
use std::sync::OnceLock;

const SCENARIO: &str = "scenarios/maze_simple.yaml";
const VEHICLE: &str = "vehicles/girona500.yaml";
/// Control steps simulated with an accepted file.
const STEPS: usize = 5;

/// Accepted: the simulator started and stepped.
fn simulate(scenario: Scenario) -> bool {
    let Ok((mut sim, _)) = Simulator::new(scenario, 1) else {
        return false;
    };
    let full = [1.0; 5];
    (0..STEPS).all(|_| sim.step(Command::Setpoints(&full)).is_ok())
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

fn default_vehicle() -> &'static Vehicle {
    static VEHICLE_FILE: OnceLock<Vehicle> = OnceLock::new();
    VEHICLE_FILE.get_or_init(|| {
        Vehicle::load(&crate::repo_root().join(VEHICLE)).expect("the shipped vehicle loads")
    })
}

fn default_scenario() -> &'static ScenarioSpec {
    static SCENARIO_FILE: OnceLock<ScenarioSpec> = OnceLock::new();
    SCENARIO_FILE.get_or_init(|| {
        let text = read(SCENARIO);
        serde_yaml_ng::from_str(&text).expect("the shipped scenario parses")
    })
}

fn read(relative: &str) -> String {
    std::fs::read_to_string(crate::repo_root().join(relative)).expect("read a shipped file")
}

/// A scenario file, with the shipped vehicle.
pub fn run_scenario(data: &[u8]) -> bool {
    text(data)
        .and_then(|t| serde_yaml_ng::from_str::<ScenarioSpec>(t).ok())
        .and_then(|spec| Scenario::new(spec, default_vehicle().clone()).ok())
        .is_some_and(simulate)
}

/// A vehicle file, in the shipped scenario.
pub fn run_vehicle(data: &[u8]) -> bool {
    text(data)
        .and_then(|t| serde_yaml_ng::from_str::<VehicleSpec>(t).ok())
        .and_then(|spec| Vehicle::from_spec(spec).ok())
        .and_then(|vehicle| Scenario::new(default_scenario().clone(), vehicle).ok())
        .is_some_and(simulate)
}

fn shipped(folder: &str) -> Vec<Vec<u8>> {
    let mut paths: Vec<_> = std::fs::read_dir(crate::repo_root().join(folder))
        .expect("list shipped files")
        .map(|e| e.expect("list shipped files").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| std::fs::read(p).expect("read a shipped file"))
        .collect()
}

pub fn scenario_seeds() -> Vec<Vec<u8>> {
    shipped("scenarios")
}

pub fn vehicle_seeds() -> Vec<Vec<u8>> {
    shipped("vehicles")
}
