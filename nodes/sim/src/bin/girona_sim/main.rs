//! girona_sim: the Girona 500 simulator as a ROS 2 node, or headless from the command
//! line for vehicle engineers (`--headless`, no DDS at all).

mod graph;
mod headless;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args
        .iter()
        .take_while(|a| *a != "--ros-args")
        .any(|a| a == "--headless")
    {
        return headless::run(&args);
    }
    if auv_runtime::args::help_requested() {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}

/// The scenario used when none is given: the repository's scenarios/ directory.
fn default_scenario(file: &str) -> String {
    format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"))
}
