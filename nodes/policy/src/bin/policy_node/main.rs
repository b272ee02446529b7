//! policy_node: an ONNX PPO policy (checked against docs/policy_contract.md) driving
//! the Girona 500's thrusters from its sensors, with a watchdog that commands zero
//! thrust when an input goes stale and hot reload of the model file.

mod graph;
mod reload;

fn main() -> anyhow::Result<()> {
    if auv_runtime::args::help_requested() {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
