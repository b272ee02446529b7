//! sonar_publisher: the 5-beam sonar of the vehicle file, cast against the scenario's
//! obstacles at the ground-truth pose, published as sensor_msgs/LaserScan with the
//! stamp of that pose.

use anyhow::{Context, Result};
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::LaserScan;
use auv_msgs::tf2_msgs::TFMessage;
use auv_runtime::qos;
use auv_sensors::follow::{EpisodeTracker, RateGate, due_pose};
use auv_sensors::node::{About, SensorNode, follow_events, open, sensor_config};
use auv_sensors::sonar::{Sonar, SonarConfig, SonarNoise};
use auv_sensors::tf::static_mount;
use auv_sim::frames::swap_flu_frd;
use auv_sim::world::World;
use nalgebra::{UnitQuaternion, Vector3};
use std::time::Duration;

fn main() -> Result<()> {
    let Some(SensorNode {
        mut node,
        scenario_path: path,
        scenario,
        seed,
        robot,
    }) = open(
        &About {
            name: "sonar_publisher",
            what: "the vehicle file's sonar as a ROS 2 node.",
            outputs: "sonar/scan (sensor_msgs/LaserScan, stamped like its pose), /tf_static",
            default_scenario: concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/maze_simple.yaml"
            ),
            robot_help: "frame prefix: <robot>/sonar",
        },
        &[],
    )?
    else {
        return Ok(());
    };
    let config = sensor_config(&scenario, "sonar", SonarConfig::from_yaml)?;
    let sonar = Sonar::new(config.clone()).context("vehicle file, sensors.sonar")?;
    let mut tracker = EpisodeTracker::new(scenario, seed)?;
    if !matches!(tracker.world(), World::Obstacles(_)) {
        log::warn!(
            "{}: no obstacle field, every beam reads max range",
            path.display()
        );
    }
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
            if let Some(seed) = follow_events(&mut tracker, &events)? {
                noise = SonarNoise::new(&config, seed)?;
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
