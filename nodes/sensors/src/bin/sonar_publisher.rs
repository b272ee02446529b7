//! sonar_publisher: the 5-beam sonar of the vehicle file, cast against the scenario's
//! obstacles at the ground-truth pose, published as sensor_msgs/LaserScan with the
//! stamp of that pose.

use anyhow::{Context, Result, bail};
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::LaserScan;
use auv_msgs::tf2_msgs::TFMessage;
use auv_runtime::{NodeConfig, ParamSpec, RosNode, qos};
use auv_sensors::follow::{EpisodeTracker, RateGate, due_pose};
use auv_sensors::sonar::{Sonar, SonarConfig, SonarNoise};
use auv_sensors::tf::static_mount;
use auv_sim::Scenario;
use auv_sim::frames::swap_flu_frd;
use auv_sim::world::World;
use nalgebra::{UnitQuaternion, Vector3};
use std::path::PathBuf;
use std::time::Duration;

fn params() -> Vec<ParamSpec> {
    vec![
        ParamSpec::string(
            "scenario",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/maze_simple.yaml"
            ),
            "scenario file: the same one girona_sim runs",
        ),
        ParamSpec::integer(
            "seed",
            0,
            "girona_sim's seed (episode k is seeded seed + k)",
        )
        .range(0.0, 9.0e15),
        ParamSpec::string("robot_name", "girona500", "frame prefix: <robot>/sonar"),
    ]
}

fn main() -> Result<()> {
    if auv_runtime::args::help_requested() {
        print!(
            "sonar_publisher: the vehicle file's sonar as a ROS 2 node.\n\n\
             usage: sonar_publisher [--ros-args -p name:=value ...]\n\n\
             topics (in the node namespace, default /girona500):\n\
             \x20 in: ground_truth/odometry, episode/events\n\x20 out: sonar/scan (sensor_msgs/LaserScan, stamped like its pose), /tf_static\n\nparameters:\n{}",
            auv_runtime::params::help_table(&params())
        );
        return Ok(());
    }
    let mut node = RosNode::from_env(NodeConfig {
        name: "sonar_publisher",
        namespace: "/girona500",
        params: params(),
    })?;
    if let Some(arg) = node.user_args().first() {
        bail!("unexpected argument {arg:?}: sonar_publisher takes ROS parameters (-p name:=value)");
    }
    let path = PathBuf::from(node.param_string("scenario")?);
    let scenario = Scenario::load(&path).context("parameter `scenario`")?;
    let config = match scenario.vehicle.sensors.get("sonar") {
        Some(v) => SonarConfig::from_yaml(v).context("vehicle file, sensors.sonar")?,
        None => {
            log::warn!(
                "vehicle `{}` has no sensors.sonar: using the defaults",
                scenario.vehicle.name
            );
            SonarConfig::default()
        }
    };
    let sonar = Sonar::new(config.clone()).context("vehicle file, sensors.sonar")?;
    let seed = node.param_i64("seed")? as u64;
    let mut tracker = EpisodeTracker::new(scenario, seed)?;
    if !matches!(tracker.world(), World::Obstacles(_)) {
        log::warn!(
            "{}: no obstacle field, every beam reads max range",
            path.display()
        );
    }
    let robot = node.param_string("robot_name")?;
    let frame = format!("{robot}/sonar");
    let odom = node.subscriber::<Odometry>("ground_truth/odometry", qos::reliable(10))?;
    let events = node.subscriber::<EpisodeEvent>("episode/events", qos::reliable(100))?;
    let scans = node.publisher::<LaserScan>("sonar/scan", qos::reliable(10))?;
    let tf_static = node.publisher::<TFMessage>("/tf_static", qos::latched())?;
    let mount = UnitQuaternion::from_euler_angles(0.0, 0.0, -config.yaw_deg.to_radians());
    let position = swap_flu_frd(&Vector3::from(config.position_m));
    tf_static.publish(static_mount(
        &format!("{robot}/base_link"),
        &frame,
        position,
        mount,
    ))?;
    let mut gate = RateGate::new(config.rate_hz);
    let mut noise = SonarNoise::new(&config, tracker.episode_seed(0))?;
    let mut ranges = vec![0.0; config.beam_angles_deg.len()];
    log::info!(
        "{} beams at {:?} deg, {}-{} m, {} Hz, on {}",
        ranges.len(),
        config.beam_angles_deg,
        config.min_range_m,
        config.max_range_m,
        config.rate_hz,
        scans.topic()
    );
    let result = node.run_until_stopped(async {
        loop {
            let msg = odom.recv().await?;
            while let Some(e) = events.try_recv()? {
                if tracker.on_event(&e)? {
                    noise = SonarNoise::new(&config, tracker.episode_seed(e.episode_id))?;
                }
            }
            let Some((_, position, attitude)) = due_pose(&mut gate, &msg, "scan") else {
                continue;
            };
            let stamp = msg.header.stamp;
            let yaw = attitude.euler_angles().2;
            match tracker.world() {
                World::Obstacles(field) => {
                    sonar.scan(&field.index, position.x, position.y, yaw, &mut ranges)
                }
                World::Pipeline(_) => ranges.fill(config.max_range_m),
            }
            noise.apply(&mut ranges);
            scans.publish(sonar.laser_scan(&ranges, stamp, &frame))?;
        }
        #[allow(unreachable_code)]
        Ok::<(), anyhow::Error>(())
    });
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}
