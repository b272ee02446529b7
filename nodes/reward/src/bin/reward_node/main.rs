//! reward_node: the rewards of the paper's two tasks as a ROS 2 node (pipeline: the
//! centre line from the camera, eq. 7; obstacle: sonar and velocities, eq. 5-6), or
//! `reward_node extract IMAGE...` to run the extraction on image files (no DDS).

mod extract;
mod graph;
mod settings;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).is_some_and(|a| a == "extract") {
        return extract::run(&args[2..]);
    }
    // Before any DDS participant exists: help never touches the network.
    let before_ros_args = args.iter().take_while(|a| *a != "--ros-args");
    if before_ros_args.clone().any(|a| a == "--help" || a == "-h") {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
