//! Simulator throughput on one core: RK4 physics steps (thrusters included) and full
//! control steps (10 physics steps, depth autopilot, collision and waypoint checks) in
//! the maze worlds. Targets: 1,000,000 physics steps/s and 100,000 control steps/s.

use auv_sim::dynamics::{Dynamics, State};
use auv_sim::thrusters::ThrusterBank;
use auv_sim::vehicle::Vehicle;
use auv_sim::{Command, Scenario, Simulator};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;
use std::path::PathBuf;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn physics(c: &mut Criterion) {
    let v = Vehicle::load(&repo("vehicles/girona500.yaml")).expect("vehicle");
    let dynamics = Dynamics::new(v.clone());
    let mut bank = ThrusterBank::new(&v.thrusters);
    bank.command(&[0.8, 0.6, 0.1, -0.1, 0.2]);
    let mut state = State::at_rest(Vector3::new(0.0, 0.0, 5.0), 0.3);
    let current = Vector3::new(0.1, 0.05, 0.0);
    let mut group = c.benchmark_group("physics");
    group.throughput(Throughput::Elements(1));
    group.bench_function("rk4_step_10ms", |b| {
        b.iter(|| {
            let tau = bank.step_wrenches(0.01);
            state = dynamics.rk4_step(black_box(&state), &tau, &current, 0.01);
        })
    });
    group.finish();
}

fn control(c: &mut Criterion) {
    let mut group = c.benchmark_group("control");
    group.throughput(Throughput::Elements(1));
    for world in ["maze_simple", "maze_rocks", "maze_generated"] {
        let scenario = Scenario::load(&repo(&format!("scenarios/{world}.yaml"))).expect("scenario");
        let (mut sim, _) = Simulator::new(scenario, 3).expect("simulator");
        let mut seed = 3;
        let setpoints = [0.7, 0.5, 0.0, 0.0, 0.1];
        group.bench_function(format!("step_10hz/{world}"), |b| {
            b.iter(|| {
                let events = sim
                    .step(Command::Setpoints(black_box(&setpoints)))
                    .expect("step");
                if sim.episode().ended.is_some() {
                    seed += 1;
                    sim.reset(seed).expect("reset");
                }
                events
            })
        });
    }
    group.finish();
}

criterion_group!(benches, physics, control);
criterion_main!(benches);
