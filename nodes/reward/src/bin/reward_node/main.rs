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
    if auv_runtime::args::help_requested() {
        graph::print_help();
        return Ok(());
    }
    graph::run()
}
