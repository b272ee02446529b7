//! policy_node: an ONNX PPO policy (checked against docs/policy_contract.md) driving
//! the Girona 500's thrusters from its sensors, with a watchdog that commands zero
//! thrust when an input goes stale and hot reload of the model file; or
//! `policy_node decide --model M IMAGE...` to see a camera model's decisions on
//! pictures, or `policy_node check MODEL...` to load models through the contract
//! check (neither joins DDS).

mod check;
mod decide;
mod graph;
mod model_feed;
mod reload;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("decide") => return decide::run(&args[2..]),
        Some("check") => return check::run(&args[2..]),
        _ => {}
    }
    if auv_runtime::args::help_requested() {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
