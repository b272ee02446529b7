//! policy_node: an ONNX PPO policy (checked against docs/policy_contract.md) driving
//! the Girona 500's thrusters from its sensors, with a watchdog that commands zero
//! thrust when an input goes stale and hot reload of the model file; or
//! `policy_node decide --model M IMAGE...` to see a camera model's decisions on
//! pictures (no DDS).

mod decide;
mod graph;
mod reload;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).is_some_and(|a| a == "decide") {
        return decide::run(&args[2..]);
    }
    if auv_runtime::args::help_requested() {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
