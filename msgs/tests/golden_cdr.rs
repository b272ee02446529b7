//! Our CDR bytes and schema texts against rclpy's and rosbag2's.
//!
//! `golden/cdr_goldens.json` is written by `tests/python/gen_cdr_goldens.py` from the
//! Jazzy wheels (and, for our own and COLA2's types, the packages colcon built from
//! our `.msg` files into the venv): for each type a filled value, `rclpy.serialization.serialize_message`
//! of it, and the schema text assembled from the installed `.msg` files.

use auv_msgs::*;
use serde_json::Value;

fn goldens() -> Value {
    serde_json::from_str(include_str!("golden/cdr_goldens.json")).expect("golden JSON parses")
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn check<M: RosMessage + PartialEq>(goldens: &Value) {
    let golden = &goldens[M::TYPE_NAME];
    assert!(golden.is_object(), "no golden for {}", M::TYPE_NAME);
    assert_eq!(
        M::schema_text().unwrap(),
        golden["schema"].as_str().unwrap(),
        "schema text of {}",
        M::TYPE_NAME
    );
    let Some(cdr) = golden.get("cdr") else { return };
    let value: M = serde_json::from_value(golden["value"].clone())
        .unwrap_or_else(|e| panic!("golden value of {}: {e}", M::TYPE_NAME));
    let theirs = unhex(cdr.as_str().unwrap());
    let decoded: M = decode(&theirs).unwrap();
    assert_eq!(decoded, value, "decoded {}", M::TYPE_NAME);
    let ours = encode(&value).unwrap();
    // rmw_fastrtps pads fixed-size types to a multiple of 4 bytes; we do not.
    let pad = theirs.len() - ours.len();
    assert!(
        pad < 4 && (pad == 0 || theirs.len().is_multiple_of(4)),
        "CDR length of {}",
        M::TYPE_NAME
    );
    // Fast CDR leaves alignment padding uninitialised: bytes may differ only where we
    // wrote a zero pad and the decoder ignores the byte.
    let mut padded = theirs[..ours.len()].to_vec();
    for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        if a != b {
            assert_eq!(
                *a,
                0,
                "CDR of {} differs at byte {i}: {}",
                M::TYPE_NAME,
                hex(&ours)
            );
            padded[i] = 0;
        }
    }
    assert_eq!(ours, padded, "CDR of {}", M::TYPE_NAME);
    assert_eq!(
        decode::<M>(&padded).unwrap(),
        value,
        "{} differs in data bytes",
        M::TYPE_NAME
    );
}

macro_rules! golden_tests {
    ($($test:ident: $ty:ty),* $(,)?) => {
        $(#[test] fn $test() { check::<$ty>(&goldens()); })*

        #[test]
        fn every_golden_type_is_tested() {
            let tested = [$(<$ty as RosMessage>::TYPE_NAME),*];
            let goldens = goldens();
            for name in goldens.as_object().unwrap().keys() {
                assert!(tested.contains(&name.as_str()), "golden {name} has no test");
            }
        }
    };
}

golden_tests! {
    time: builtin_interfaces::Time,
    duration: builtin_interfaces::Duration,
    header: std_msgs::Header,
    float32: std_msgs::Float32,
    float64_multi_array: std_msgs::Float64MultiArray,
    multi_array_layout: std_msgs::MultiArrayLayout,
    multi_array_dimension: std_msgs::MultiArrayDimension,
    uint32: std_msgs::UInt32,
    string: std_msgs::String,
    vector3: geometry_msgs::Vector3,
    quaternion: geometry_msgs::Quaternion,
    point: geometry_msgs::Point,
    point_stamped: geometry_msgs::PointStamped,
    pose: geometry_msgs::Pose,
    pose_with_covariance: geometry_msgs::PoseWithCovariance,
    twist: geometry_msgs::Twist,
    twist_stamped: geometry_msgs::TwistStamped,
    twist_with_covariance: geometry_msgs::TwistWithCovariance,
    wrench: geometry_msgs::Wrench,
    wrench_stamped: geometry_msgs::WrenchStamped,
    transform: geometry_msgs::Transform,
    transform_stamped: geometry_msgs::TransformStamped,
    odometry: nav_msgs::Odometry,
    imu: sensor_msgs::Imu,
    fluid_pressure: sensor_msgs::FluidPressure,
    laser_scan: sensor_msgs::LaserScan,
    range: sensor_msgs::Range,
    image: sensor_msgs::Image,
    camera_info: sensor_msgs::CameraInfo,
    region_of_interest: sensor_msgs::RegionOfInterest,
    clock: rosgraph_msgs::Clock,
    tf_message: tf2_msgs::TFMessage,
    trigger_request: std_srvs::TriggerRequest,
    trigger_response: std_srvs::TriggerResponse,
    reward_term: auv::RewardTerm,
    reward: auv::Reward,
    center_line: auv::CenterLine,
    episode_event: auv::EpisodeEvent,
    policy_step: auv::PolicyStep,
    model_chunk: auv::ModelChunk,
    experience_batch: auv::ExperienceBatch,
    worker_hello: auv::WorkerHello,
    worker_assignment: auv::WorkerAssignment,
    decimal_lat_lon: cola2_msgs::DecimalLatLon,
    ned: cola2_msgs::Ned,
    rpy: cola2_msgs::Rpy,
    nav_sts: cola2_msgs::NavSts,
    cola2_setpoints: cola2_msgs::Setpoints,
    bool6_axis: cola2_msgs::Bool6Axis,
    goal_descriptor: cola2_msgs::GoalDescriptor,
    body_velocity_req: cola2_msgs::BodyVelocityReq,
    body_force_req: cola2_msgs::BodyForceReq,
}
