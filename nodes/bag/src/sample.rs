//! A deterministic sample bag: every step of a made-up 10 Hz run on the topics of the
//! stack, with values that are simple functions of the step index, so tests in any
//! language (tests/python/bag_read_*.py) can check each decoded field, and the
//! benchmarks have data of a known shape.

use crate::{BagError, BagMetadata, BagWriter, TopicSpec, WriterOptions};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{Transform, TransformStamped, Vector3};
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_msgs::{RosMessage, auv, nav_msgs, rosgraph_msgs, sensor_msgs, tf2_msgs};

/// Sim start of the sample [ns since the epoch] (2023-11-14T22:13:20Z).
pub const START_NS: u64 = 1_700_000_000_000_000_000;
/// Control period of the sample [ns].
pub const PERIOD_NS: u64 = 100_000_000;
/// Receive latency added to each stamp for the log time [ns].
pub const LATENCY_NS: u64 = 1_000_000;

fn stamp(i: u64) -> Time {
    Time::from_nanos((START_NS + i * PERIOD_NS) as i64)
}

fn header(i: u64, frame: &str) -> Header {
    Header::new(stamp(i), frame)
}

/// One sample message: topic, type name, CDR.
pub type Entry = (&'static str, &'static str, Vec<u8>);

/// The messages of step `i`, in publication order.
pub fn step(i: u64) -> Result<Vec<Entry>, auv_msgs::CdrError> {
    let x = i as f64;
    let mut odom = nav_msgs::Odometry {
        header: header(i, "world"),
        child_frame_id: "girona500/base_link".into(),
        ..Default::default()
    };
    odom.pose.pose.position.x = 0.5 * x;
    odom.pose.pose.position.y = -x;
    odom.pose.pose.position.z = -2.0;
    odom.pose.pose.orientation.w = 1.0;
    odom.pose.covariance[0] = 0.25;
    odom.pose.covariance[35] = x;
    odom.twist.twist.linear.x = 0.125 * x;
    let setpoints =
        Float64MultiArray::vector("thrusters", vec![0.25 * x, -0.25 * x, 0.0, 0.0, 0.5]);
    let image = sensor_msgs::Image {
        header: header(i, "girona500/camera"),
        height: 3,
        width: 4,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 12,
        data: (0..36).map(|j| ((i * 7 + j) % 256) as u8).collect(),
    };
    let reward = auv::Reward {
        header: header(i, ""),
        total: 0.25 + 0.25 * x,
        terms: vec![
            auv::RewardTerm {
                name: "alive".into(),
                value: 0.25,
            },
            auv::RewardTerm {
                name: "velocity".into(),
                value: 0.25 * x,
            },
        ],
    };
    let tf = tf2_msgs::TFMessage {
        transforms: vec![TransformStamped {
            header: header(i, "world"),
            child_frame_id: "girona500/base_link".into(),
            transform: Transform {
                translation: Vector3 {
                    x: 0.5 * x,
                    y: -x,
                    z: -2.0,
                },
                rotation: odom.pose.pose.orientation,
            },
        }],
    };
    let clock = rosgraph_msgs::Clock { clock: stamp(i) };
    let mut out = vec![
        entry("/clock", &clock)?,
        entry("/girona500/ground_truth/odometry", &odom)?,
        entry("/girona500/thrusters/setpoints", &setpoints)?,
        entry("/girona500/camera/image_raw", &image)?,
        entry("/girona500/reward", &reward)?,
        entry("/tf", &tf)?,
    ];
    if i.is_multiple_of(5) {
        let event = auv::EpisodeEvent {
            header: header(i, ""),
            kind: ((i / 5) % 6) as u8,
            waypoint_index: i as u32,
            episode_id: 3,
        };
        out.push(entry("/girona500/episode/events", &event)?);
    }
    Ok(out)
}

fn entry<M: RosMessage>(topic: &'static str, m: &M) -> Result<Entry, auv_msgs::CdrError> {
    Ok((topic, M::TYPE_NAME, auv_msgs::encode(m)?))
}

/// Writes `steps` steps into a new bag at `dir`.
pub fn write_sample_bag(
    dir: &std::path::Path,
    options: WriterOptions,
    steps: u64,
) -> Result<BagMetadata, BagError> {
    let mut writer = BagWriter::create(dir, options)?;
    let mut ids = std::collections::BTreeMap::new();
    for i in 0..steps {
        let messages = step(i).map_err(|e| BagError::Topic {
            topic: "sample".into(),
            reason: e.to_string(),
        })?;
        for (topic, type_name, data) in messages {
            let id = match ids.get(topic) {
                Some(id) => *id,
                None => {
                    let id = writer.add_topic(TopicSpec::known(topic, type_name))?;
                    ids.insert(topic, id);
                    id
                }
            };
            let t = START_NS + i * PERIOD_NS;
            writer.write(id, t + LATENCY_NS, t, &data)?;
        }
    }
    writer.finish()
}
