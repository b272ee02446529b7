//! CDR payloads of every message type a node reads. The first byte picks the type;
//! the rest is the payload (encapsulation header included). A payload that decodes
//! must encode again, and that encoding must decode to the same bytes: what a node
//! accepted, it can record and replay unchanged.

use auv_msgs::RosMessage;
use auv_msgs::auv::{
    CenterLine, EpisodeEvent, ExperienceBatch, ModelChunk, PolicyStep, Reward, RewardTerm,
};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::sensor_msgs::{CameraInfo, Image, Imu, LaserScan};
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_msgs::tf2_msgs::TFMessage;

/// Decodes, re-encodes and decodes again as `M`.
fn round_trip<M: RosMessage>(payload: &[u8]) -> bool {
    let Ok(message) = cdr::decode::<M>(payload) else {
        return false;
    };
    let encoded = cdr::encode(&message)
        .unwrap_or_else(|e| panic!("{}: a decoded message does not encode: {e}", M::TYPE_NAME));
    let again = cdr::decode::<M>(&encoded)
        .unwrap_or_else(|e| panic!("{}: our own encoding does not decode: {e}", M::TYPE_NAME));
    let twice = cdr::encode(&again).expect("encodes");
    assert!(
        twice == encoded,
        "{}: encoding is not stable across a round trip",
        M::TYPE_NAME
    );
    true
}

/// A type's name and its round trip.
type Decoder = (&'static str, fn(&[u8]) -> bool);

/// The types, in the order the selector byte indexes them.
const DECODERS: &[Decoder] = &[
    (PolicyStep::TYPE_NAME, round_trip::<PolicyStep>),
    (Reward::TYPE_NAME, round_trip::<Reward>),
    (EpisodeEvent::TYPE_NAME, round_trip::<EpisodeEvent>),
    (CenterLine::TYPE_NAME, round_trip::<CenterLine>),
    (LaserScan::TYPE_NAME, round_trip::<LaserScan>),
    (Image::TYPE_NAME, round_trip::<Image>),
    (CameraInfo::TYPE_NAME, round_trip::<CameraInfo>),
    (TwistStamped::TYPE_NAME, round_trip::<TwistStamped>),
    (Imu::TYPE_NAME, round_trip::<Imu>),
    (Odometry::TYPE_NAME, round_trip::<Odometry>),
    (
        Float64MultiArray::TYPE_NAME,
        round_trip::<Float64MultiArray>,
    ),
    (Clock::TYPE_NAME, round_trip::<Clock>),
    (TFMessage::TYPE_NAME, round_trip::<TFMessage>),
    // A distributed learner's and its workers' (appended: earlier selectors keep
    // their types).
    (ModelChunk::TYPE_NAME, round_trip::<ModelChunk>),
    (ExperienceBatch::TYPE_NAME, round_trip::<ExperienceBatch>),
];

pub fn run(data: &[u8]) -> bool {
    data.split_first().is_some_and(|(&selector, payload)| {
        (DECODERS[selector as usize % DECODERS.len()].1)(payload)
    })
}

fn header() -> Header {
    Header::new(Time::from_nanos(1_234_567_890), "girona500/base_link")
}

/// `message` as an input of this target: its selector, then its CDR.
fn seed<M: RosMessage>(message: M) -> Vec<u8> {
    let index = DECODERS
        .iter()
        .position(|(name, _)| *name == M::TYPE_NAME)
        .expect("every seeded type has a decoder");
    let mut input = vec![index as u8];
    input.extend(cdr::encode(&message).expect("seed messages encode"));
    input
}

pub fn seeds() -> Vec<Vec<u8>> {
    vec![
        seed(PolicyStep {
            header: header(),
            observation: vec![0.5; 13],
            action: vec![0.1, -0.2],
            log_prob: -1.0,
            value: 2.0,
            model_id: "obstacle.onnx@v1".into(),
        }),
        seed(Reward {
            header: header(),
            total: 1.0,
            terms: vec![RewardTerm {
                name: "alive".into(),
                value: 0.1,
            }],
        }),
        seed(EpisodeEvent {
            header: header(),
            kind: EpisodeEvent::DONE,
            waypoint_index: 2,
            episode_id: 7,
        }),
        seed(CenterLine {
            header: header(),
            detected: true,
            rho: 10.0,
            theta: 0.3,
            distance_to_center: 0.1,
            num_lines: 4,
        }),
        seed(LaserScan {
            header: header(),
            ranges: vec![1.0, 2.0, f32::INFINITY, 4.0, 5.0],
            range_max: 10.0,
            ..Default::default()
        }),
        seed(Image {
            header: header(),
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            step: 9,
            data: vec![7; 18],
            ..Default::default()
        }),
        seed(CameraInfo {
            header: header(),
            ..Default::default()
        }),
        seed(TwistStamped {
            header: header(),
            ..Default::default()
        }),
        seed(Imu {
            header: header(),
            ..Default::default()
        }),
        seed(Odometry {
            header: header(),
            ..Default::default()
        }),
        seed(Float64MultiArray::vector(
            "thrusters@1.000000000",
            vec![0.5; 5],
        )),
        seed(Clock::default()),
        seed(TFMessage::default()),
        seed(ModelChunk {
            version: 3,
            sha256: "ab".repeat(32),
            size: 4,
            index: 0,
            count: 1,
            data: vec![1, 2, 3, 4],
            ..Default::default()
        }),
        seed(ExperienceBatch {
            header: header(),
            worker: "/worker1".into(),
            envs: 1,
            steps: 2,
            sensor: vec![0.5; 4],
            log_probs: vec![-1.0; 2],
            ended: vec![false, true],
            episode_seeds: vec![274877906944],
            episode_endings: vec![EpisodeEvent::DONE],
            sensor_mean: vec![0.1, 0.2],
            ..Default::default()
        }),
    ]
}
