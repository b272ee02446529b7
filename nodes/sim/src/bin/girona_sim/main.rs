//! girona_sim: the Girona 500 simulator as a ROS 2 node, or headless from the command
//! line for vehicle engineers (`--headless`, no DDS at all).

mod graph;
mod headless;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let before_ros_args = args.iter().take_while(|a| *a != "--ros-args");
    if before_ros_args.clone().any(|a| a == "--headless") {
        return headless::run(&args);
    }
    // Before any DDS participant exists: help never touches the network.
    if before_ros_args.clone().any(|a| a == "--help" || a == "-h") {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}

/// The scenario used when none is given: the repository's scenarios/ directory.
fn default_scenario(file: &str) -> String {
    format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"))
}
