//! policy_node: an ONNX PPO policy (checked against docs/policy_contract.md) driving
//! the Girona 500's thrusters from its sensors, with a watchdog that commands zero
//! thrust when an input goes stale and hot reload of the model file.

mod graph;
mod reload;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    // Before any DDS participant exists: help never touches the network.
    let before_ros_args = args.iter().take_while(|a| *a != "--ros-args");
    if before_ros_args.clone().any(|a| a == "--help" || a == "-h") {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
