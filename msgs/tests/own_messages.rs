//! Our own message types: schemas resolve through their dependencies, CDR round-trips,
//! and malformed payloads are errors rather than panics.

use auv_msgs::auv::*;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::sensor_msgs::Image;
use auv_msgs::std_msgs::Header;
use auv_msgs::*;

fn header() -> Header {
    Header::new(
        Time {
            sec: 12,
            nanosec: 500_000_000,
        },
        "girona500/base_link",
    )
}

#[test]
fn reward_schema_lists_each_dependency_once_in_rosbag2_order() {
    let text = Reward::schema_text().unwrap();
    let sections: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("MSG: "))
        .collect();
    assert_eq!(
        sections,
        [
            "auv_msgs/RewardTerm",
            "std_msgs/Header",
            "builtin_interfaces/Time"
        ]
    );
    assert!(text.starts_with(include_str!("../msg/Reward.msg")));
}

#[test]
fn every_definition_resolves() {
    for (pkg, ns, ty, _) in schema::DEFINITIONS {
        let name = format!("{pkg}/{ns}/{ty}");
        schema::full_text(&name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn unknown_and_malformed_names_are_errors() {
    assert_eq!(
        schema::full_text("foo_msgs/msg/Bar"),
        Err(SchemaError::Unknown("foo_msgs/msg/Bar".into()))
    );
    assert!(matches!(
        schema::full_text("nonsense"),
        Err(SchemaError::BadName(_))
    ));
}

#[test]
fn type_names_split_for_dds() {
    assert_eq!(
        PolicyStep::type_name().dds_type(),
        "auv_msgs::msg::dds_::PolicyStep_"
    );
    assert_eq!(Reward::type_name().to_string(), "auv_msgs/msg/Reward");
}

#[test]
fn own_messages_round_trip() {
    let reward = Reward {
        header: header(),
        total: -0.75,
        terms: vec![
            RewardTerm {
                name: "alive".into(),
                value: 0.25,
            },
            RewardTerm {
                name: "velocity".into(),
                value: -1.0,
            },
        ],
    };
    assert_eq!(decode::<Reward>(&encode(&reward).unwrap()).unwrap(), reward);
    let line = CenterLine {
        header: header(),
        detected: true,
        rho: -12.5,
        theta: 3.0,
        distance_to_center: 4.0,
        num_lines: 7,
    };
    assert_eq!(decode::<CenterLine>(&encode(&line).unwrap()).unwrap(), line);
    let event = EpisodeEvent {
        header: header(),
        kind: EpisodeEvent::WAYPOINT_REACHED,
        waypoint_index: 2,
        episode_id: 9,
    };
    assert_eq!(
        decode::<EpisodeEvent>(&encode(&event).unwrap()).unwrap(),
        event
    );
    assert_eq!(
        EpisodeEvent::kind_name(event.kind),
        Some("WAYPOINT_REACHED")
    );
    assert_eq!(EpisodeEvent::kind_name(6), None);
    let step = PolicyStep {
        header: header(),
        observation: vec![0.5; 13],
        action: vec![0.1, -0.2, 0.3],
        log_prob: -2.5,
        value: 1.5,
        model_id: "obstacle_v1".into(),
    };
    assert_eq!(decode::<PolicyStep>(&encode(&step).unwrap()).unwrap(), step);
}

#[test]
fn truncated_and_foreign_payloads_are_errors() {
    let image = Image {
        header: header(),
        height: 2,
        width: 2,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 6,
        data: vec![7; 12],
    };
    let bytes = encode(&image).unwrap();
    for cut in [0, 3, 4, 10, bytes.len() - 1] {
        assert!(
            decode::<Image>(&bytes[..cut]).is_err(),
            "cut at {cut} decoded"
        );
    }
    let mut foreign = bytes.clone();
    foreign[1] = 0x03;
    assert!(matches!(
        decode::<Image>(&foreign),
        Err(CdrError::Encapsulation(0, 3))
    ));
    assert!(matches!(
        decode::<Time>(&bytes),
        Err(CdrError::Trailing { .. })
    ));
}

#[test]
fn big_endian_payloads_decode() {
    let be = [
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x1d, 0xcd, 0x65, 0x00,
    ];
    assert_eq!(
        decode::<Time>(&be).unwrap(),
        Time {
            sec: 12,
            nanosec: 500_000_000
        }
    );
}
