//! camera_publisher: the vehicle file's camera over the scenario's pipeline field at the
//! ground-truth pose: camera/image_raw (rgb8), camera/camera_info, and the true pipe
//! centre line on camera/center_line_truth, all with the stamp of that pose.

use anyhow::{Context, Result, bail};
use auv_msgs::auv::{CenterLine, EpisodeEvent};
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::{CameraInfo, Image};
use auv_msgs::std_msgs::Header;
use auv_msgs::tf2_msgs::TFMessage;
use auv_runtime::qos;
use auv_sensors::camera::{Appearance, CameraConfig, GroundTruth, Renderer};
use auv_sensors::follow::{EpisodeTracker, RateGate, due_pose};
use auv_sensors::node::{About, SensorNode, follow_events, open};
use auv_sensors::tf::static_mount;
use auv_sim::world::World;
use std::time::Duration;

fn center_line(truth: &GroundTruth, header: Header, config: &CameraConfig) -> CenterLine {
    let (cx, cy) = (
        f64::from(config.width) / 2.0,
        f64::from(config.height) / 2.0,
    );
    let distance = (cx * truth.theta_rad.cos() + cy * truth.theta_rad.sin() - truth.rho_px).abs();
    CenterLine {
        header,
        detected: truth.visible,
        rho: if truth.visible { truth.rho_px } else { 0.0 },
        theta: if truth.visible { truth.theta_rad } else { 0.0 },
        distance_to_center: if truth.visible { distance } else { 0.0 },
        num_lines: 0,
    }
}

fn main() -> Result<()> {
    let Some(SensorNode {
        mut node,
        scenario_path: path,
        scenario,
        seed,
        robot,
    }) = open(
        &About {
            name: "camera_publisher",
            what: "the vehicle file's camera as a ROS 2 node.",
            outputs: "camera/image_raw (rgb8), camera/camera_info, camera/center_line_truth, /tf_static",
            default_scenario: concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/pipeline_straight.yaml"
            ),
            robot_help: "frame prefix: <robot>/camera_optical",
        },
        &[],
    )?
    else {
        return Ok(());
    };
    let config = CameraConfig::from_sensors(&scenario.vehicle.sensors)
        .with_context(|| format!("vehicle `{}`", scenario.vehicle.name))?;
    let base = Appearance::from_mapping(&scenario.spec.appearance)
        .with_context(|| format!("{}: appearance", path.display()))?;
    let mut tracker = EpisodeTracker::new(scenario, seed)?;
    if !matches!(tracker.world(), World::Pipeline(_)) {
        bail!(
            "{}: camera_publisher renders pipeline fields; this scenario has an obstacle field",
            path.display()
        );
    }
    let mut renderer = Renderer::new(&config, &base.for_episode(tracker.episode_seed(0)))?;
    let frame = format!("{robot}/camera_optical");
    let odom = node.subscriber::<Odometry>("ground_truth/odometry", qos::reliable(10))?;
    let events = node.subscriber::<EpisodeEvent>("episode/events", qos::reliable(100))?;
    let images = node.publisher::<Image>("camera/image_raw", qos::reliable(5))?;
    let infos = node.publisher::<CameraInfo>("camera/camera_info", qos::reliable(5))?;
    let truths = node.publisher::<CenterLine>("camera/center_line_truth", qos::reliable(10))?;
    let tf_static = node.publisher::<TFMessage>("/tf_static", qos::latched())?;
    let (position, rotation) = config.mount_in_body_flu();
    tf_static.publish(static_mount(
        &format!("{robot}/base_link"),
        &frame,
        position,
        rotation,
    ))?;
    let mut gate = RateGate::new(config.rate_hz);
    let mut buffer = Vec::new();
    log::info!(
        "{}x{} rgb8, {} deg horizontal field of view, {} Hz, on {}",
        config.width,
        config.height,
        config.horizontal_fov_deg,
        config.rate_hz,
        images.topic()
    );
    let result = node.run_until_stopped(async {
        loop {
            let msg = odom.recv().await?;
            if let Some(seed) = follow_events(&mut tracker, &events)? {
                renderer.set_appearance(&base.for_episode(seed))?;
            }
            let Some((stamp_ns, position, attitude)) = due_pose(&mut gate, &msg, "frame") else {
                continue;
            };
            let stamp = msg.header.stamp;
            let World::Pipeline(field) = tracker.world() else {
                continue;
            };
            let frame_seed = stamp_ns ^ tracker.episode_seed(tracker.episode_id()).rotate_left(32);
            let truth = renderer.render(field, position, attitude, frame_seed, &mut buffer);
            let header = Header::new(stamp, &frame);
            images.publish(config.image(stamp, &frame, buffer.clone()))?;
            infos.publish(config.camera_info(&renderer.intrinsics(), stamp, &frame))?;
            truths.publish(center_line(&truth, header, &config))?;
        }
        #[allow(unreachable_code)]
        Ok::<(), anyhow::Error>(())
    });
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}
