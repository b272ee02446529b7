//! beacon_publisher: the vehicle file's acoustic beacon receiver, measuring range and
//! bearing to the pinger of the waypoint being tracked at the ground-truth pose,
//! published as geometry_msgs/PointStamped (the beacon in base_link) with the stamp of
//! that pose. A lost or out-of-range fix publishes nothing that cycle; every pose
//! handled, fix or not, is then told on beacon/progress (std_msgs/Header with the
//! pose's stamp), so a consumer that must not decide before the fixes of a stamp are
//! in (policy_node in lockstep) knows when no more are coming.

use anyhow::{Context, Result, bail};
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::geometry_msgs::PointStamped;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::std_msgs::Header;
use auv_runtime::qos;
use auv_sensors::beacon::{Beacon, BeaconConfig, BeaconNoise};
use auv_sensors::follow::{EpisodeTracker, RateGate, due_pose};
use auv_sensors::node::{About, SensorNode, follow_events, open, sensor_config};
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
            name: "beacon_publisher",
            what: "range and bearing to the current waypoint's acoustic beacon.",
            outputs: "beacon/relative (geometry_msgs/PointStamped: the beacon in base_link, stamped like its pose), \
                      beacon/progress (std_msgs/Header: each pose handled, fix or not)",
            default_scenario: concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/maze_generated.yaml"
            ),
            robot_help: "frame prefix: fixes are in <robot>/base_link",
        },
        &[],
    )?
    else {
        return Ok(());
    };
    let config = sensor_config(&scenario, "beacon", BeaconConfig::from_yaml)?;
    let beacon = Beacon::new(config.clone()).context("vehicle file, sensors.beacon")?;
    let mut tracker = EpisodeTracker::new(scenario, seed)?;
    if tracker.target_m().is_none() {
        bail!(
            "{}: the world has no waypoints, so there is no beacon to range",
            path.display()
        );
    }
    let frame = format!("{robot}/base_link");
    let odom = node.subscriber::<Odometry>("ground_truth/odometry", qos::reliable(10))?;
    let events = node.subscriber::<EpisodeEvent>("episode/events", qos::reliable(100))?;
    let fixes = node.publisher::<PointStamped>("beacon/relative", qos::reliable(10))?;
    let progress = node.publisher::<Header>("beacon/progress", qos::reliable(10))?;
    let mut gate = RateGate::new(config.rate_hz);
    let mut noise = BeaconNoise::new(tracker.episode_seed(0));
    log::info!(
        "beacon fixes to {} m, noise {} m / {} deg, dropouts {}, {} Hz, on {}",
        config.max_range_m,
        config.range_noise_std_m,
        config.bearing_noise_std_deg,
        config.dropout_probability,
        config.rate_hz,
        fixes.topic()
    );
    let result = node.run_until_stopped(async {
        loop {
            let msg = odom.recv().await?;
            if let Some(seed) = follow_events(&mut tracker, &events)? {
                noise = BeaconNoise::new(seed);
            }
            if let Some((_, position, attitude)) = due_pose(&mut gate, &msg, "beacon fix") {
                tracker.follow_pose([position.x, position.y]);
                if let Some(target) = tracker.target_m() {
                    let yaw = attitude.euler_angles().2;
                    let at = [position.x, position.y];
                    if let Some(fix) = beacon.measure(at, yaw, target, &mut noise) {
                        fixes.publish(Beacon::point_stamped(fix, msg.header.stamp, &frame))?;
                    }
                }
            }
            // After the fix: one participant sends in order, so a reader that has this
            // stamp's progress has its fix too.
            progress.publish(Header::new(msg.header.stamp, &frame))?;
        }
        #[allow(unreachable_code)]
        Ok::<(), anyhow::Error>(())
    });
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}
