//! The DDS side of `bag_record` and `bag_play` (the rest of this library knows no
//! DDS): publishers and subscribers for a type named at run time, moving CDR bytes,
//! rosbag2 QoS to and from the middleware's, and the topics seen in the graph.

use crate::qos::{self, QosProfile, RmwTime};
use crate::types::{self, TypeVisitor};
use auv_msgs::RosMessage;
use auv_runtime::{Publisher, RosNode, RuntimeError, SampleInfo, Subscriber};
use futures::future::LocalBoxFuture;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use std::time::Duration;

/// A subscription whose messages come out as CDR bytes.
pub trait RawSubscriber {
    fn topic(&self) -> &str;
    /// The next message, serialized, with its writer and sequence number.
    fn recv_raw(&self) -> LocalBoxFuture<'_, Result<(Vec<u8>, SampleInfo), RuntimeError>>;
}

/// A publisher fed CDR bytes.
pub trait RawPublisher {
    fn topic(&self) -> &str;
    /// Decodes `data` as the publisher's type and publishes it.
    fn publish_raw(&self, data: &[u8]) -> Result<(), RuntimeError>;
    fn subscription_count(&self, node: &RosNode) -> usize;
    /// [`Publisher::wait_delivered`].
    fn wait_delivered(&self, max_wait: Duration) -> Result<bool, RuntimeError>;
}

impl<M: RosMessage> RawSubscriber for Subscriber<M> {
    fn topic(&self) -> &str {
        Subscriber::topic(self)
    }
    fn recv_raw(&self) -> LocalBoxFuture<'_, Result<(Vec<u8>, SampleInfo), RuntimeError>> {
        Box::pin(async move {
            let (message, info) = self.recv_with_info().await?;
            let data = auv_msgs::encode(&message).map_err(|e| RuntimeError::Receive {
                topic: Subscriber::topic(self).to_owned(),
                type_name: M::TYPE_NAME,
                reason: e.to_string(),
            })?;
            Ok((data, info))
        })
    }
}

impl<M: RosMessage> RawPublisher for Publisher<M> {
    fn topic(&self) -> &str {
        Publisher::topic(self)
    }
    fn publish_raw(&self, data: &[u8]) -> Result<(), RuntimeError> {
        let message = auv_msgs::decode::<M>(data).map_err(|e| RuntimeError::Publish {
            topic: Publisher::topic(self).to_owned(),
            reason: format!("payload is not a {}: {e}", M::TYPE_NAME),
        })?;
        self.publish(message)
    }
    fn subscription_count(&self, node: &RosNode) -> usize {
        Publisher::subscription_count(self, node)
    }
    fn wait_delivered(&self, max_wait: Duration) -> Result<bool, RuntimeError> {
        Publisher::wait_delivered(self, max_wait)
    }
}

/// A subscriber of `type_name` on `topic`; `None` when the type is unknown here.
pub fn subscribe(
    node: &mut RosNode,
    topic: &str,
    type_name: &str,
    qos: ros2_client::QosProfile,
) -> Option<Result<Box<dyn RawSubscriber>, RuntimeError>> {
    struct Make<'a>(&'a mut RosNode, &'a str, ros2_client::QosProfile);
    impl TypeVisitor for Make<'_> {
        type Output = Result<Box<dyn RawSubscriber>, RuntimeError>;
        fn visit<M: RosMessage>(self) -> Self::Output {
            Ok(Box::new(self.0.subscriber::<M>(self.1, self.2)?))
        }
    }
    types::visit(type_name, Make(node, topic, qos))
}

/// A publisher of `type_name` on `topic`; `None` when the type is unknown here.
pub fn publisher(
    node: &mut RosNode,
    topic: &str,
    type_name: &str,
    qos: ros2_client::QosProfile,
) -> Option<Result<Box<dyn RawPublisher>, RuntimeError>> {
    struct Make<'a>(&'a mut RosNode, &'a str, ros2_client::QosProfile);
    impl TypeVisitor for Make<'_> {
        type Output = Result<Box<dyn RawPublisher>, RuntimeError>;
        fn visit<M: RosMessage>(self) -> Self::Output {
            Ok(Box::new(self.0.publisher::<M>(self.1, self.2)?))
        }
    }
    types::visit(type_name, Make(node, topic, qos))
}

fn duration(t: RmwTime) -> Option<std::time::Duration> {
    (t != RmwTime::INFINITE && t != RmwTime::ZERO)
        .then(|| std::time::Duration::new(t.sec, t.nsec.min(999_999_999) as u32))
}

/// The middleware profile for an offered rosbag2 profile (bag_play offers what the
/// original publisher offered). Depth is at least 10 so bursts are not cut short.
pub fn to_middleware(p: &QosProfile) -> ros2_client::QosProfile {
    let reliability = match p.reliability {
        qos::Reliability::BestEffort => Reliability::BestEffort,
        _ => Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        },
    };
    let durability = match p.durability {
        qos::Durability::TransientLocal => Durability::TransientLocal,
        _ => Durability::Volatile,
    };
    ros2_client::QosProfile::subscription_default()
        .reliability(reliability)
        .durability(durability)
        .history(History::KeepLast {
            depth: (p.depth as usize).max(10),
        })
        .deadline(duration(p.deadline))
        .lifespan(duration(p.lifespan))
}

/// What a recorder asks for to match every publisher offering `p` (rosbag2's
/// `adapt_request_to_offers`): the offered reliability and durability, a deep
/// keep-last history (never KeepAll: RustDDS caps it at 64 silently).
pub fn request_for(p: &QosProfile, depth: usize) -> ros2_client::QosProfile {
    to_middleware(p).history(History::KeepLast { depth })
}

/// A recorder's history on a reliable topic: rustdds evicts the oldest samples past
/// the depth whether the recorder has taken them or not, so this is how long the
/// recorder may be descheduled without losing any: 0.8 s at the fastest lockstep
/// (about 1 300 steps/s), where 100 (80 ms) lost runs of messages in a soak.
pub const RELIABLE_RECORD_DEPTH: usize = 1000;

/// A recorder's history on best-effort topics (losing samples is allowed there) and on
/// image and point-cloud types whatever their reliability: the reader holds a full
/// history in memory, and a 640x480 rgb8 frame is 0.9 MB.
pub const SHALLOW_RECORD_DEPTH: usize = 100;

/// Types whose messages are large enough that a deep history would cost gigabytes.
const LARGE_TYPES: [&str; 3] = [
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CompressedImage",
    "sensor_msgs/msg/PointCloud2",
];

/// The history a recorder asks for on `topic` when not told otherwise.
pub fn record_depth(topic: &GraphTopic) -> usize {
    let reliable = topic.offered.reliability != qos::Reliability::BestEffort;
    if reliable && !LARGE_TYPES.contains(&topic.type_name.as_str()) {
        RELIABLE_RECORD_DEPTH
    } else {
        SHALLOW_RECORD_DEPTH
    }
}

/// A topic seen in the DDS graph: ROS name, ROS type and what its endpoint offers.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphTopic {
    pub name: String,
    pub type_name: String,
    pub offered: QosProfile,
}

/// `rt/a/b` -> `/a/b`; other DDS topics (services, discovery) are not ROS topics.
fn ros_topic_name(dds: &str) -> Option<String> {
    dds.strip_prefix("rt/").map(|rest| format!("/{rest}"))
}

/// `pkg::msg::dds_::Type_` -> `pkg/msg/Type`.
fn ros_type_name(dds: &str) -> Option<String> {
    let parts: Vec<&str> = dds.split("::").collect();
    match parts[..] {
        [pkg, ns, "dds_", ty] => Some(format!("{pkg}/{ns}/{}", ty.strip_suffix('_')?)),
        _ => None,
    }
}

/// The type ros2-client's own /clock readers announce, whoever publishes /clock.
const PHANTOM_CLOCK_TYPE: &str = "builtin_interfaces/msg/Time";

/// ROS topics the context's participant has discovered so far, with QoS.
pub fn graph_topics(context: &ros2_client::Context) -> Vec<GraphTopic> {
    use ros2_client::dds::rustdds::policy;
    let mut out: Vec<GraphTopic> = Vec::new();
    for t in context.discovered_topics_raw() {
        let data = &t.topic_data;
        let (Some(name), Some(type_name)) =
            (ros_topic_name(&data.name), ros_type_name(&data.type_name))
        else {
            continue;
        };
        let mut offered = QosProfile::publisher_default();
        if let Some(policy::Reliability::BestEffort) = data.reliability {
            offered.reliability = qos::Reliability::BestEffort;
        }
        if let Some(policy::Durability::TransientLocal) = data.durability {
            offered.durability = qos::Durability::TransientLocal;
        }
        match data.history {
            Some(policy::History::KeepLast { depth }) => offered.depth = depth.max(1) as u64,
            Some(policy::History::KeepAll) => offered.history = qos::History::KeepAll,
            None => {}
        }
        let topic = GraphTopic {
            name,
            type_name,
            offered,
        };
        match out.iter_mut().find(|g| g.name == topic.name) {
            // ros2-client's spinner reads /clock as builtin_interfaces/msg/Time in every
            // node; the real publisher's type (rosgraph_msgs/msg/Clock) wins over it.
            Some(g) if g.type_name == PHANTOM_CLOCK_TYPE => *g = topic,
            Some(_) => {}
            None => out.push(topic),
        }
    }
    // A /clock seen only as that phantom has no publisher yet: recording it now would
    // subscribe, and record, the wrong type for good.
    out.retain(|g| g.type_name != PHANTOM_CLOCK_TYPE || g.name != "/clock");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names_become_ros_names() {
        assert_eq!(
            ros_topic_name("rt/girona500/dvl/twist").as_deref(),
            Some("/girona500/dvl/twist")
        );
        assert_eq!(ros_topic_name("rq/x/resetRequest"), None);
        assert_eq!(
            ros_type_name("geometry_msgs::msg::dds_::TwistStamped_").as_deref(),
            Some("geometry_msgs/msg/TwistStamped")
        );
        assert_eq!(ros_type_name("DCPSParticipant"), None);
    }

    #[test]
    fn offered_qos_maps_to_the_middleware() {
        let mut p = QosProfile::publisher_default();
        p.reliability = qos::Reliability::BestEffort;
        p.durability = qos::Durability::TransientLocal;
        let m = to_middleware(&p);
        assert_eq!(m.reliability, Reliability::BestEffort);
        assert_eq!(m.durability, Durability::TransientLocal);
        assert_eq!(m.deadline, None);
    }

    #[test]
    fn recorders_keep_a_deep_history_of_reliable_topics_unless_they_are_large() {
        let topic = |type_name: &str, reliability| GraphTopic {
            name: "/t".into(),
            type_name: type_name.into(),
            offered: QosProfile {
                reliability,
                ..QosProfile::publisher_default()
            },
        };
        let reliable = qos::Reliability::Reliable;
        let best_effort = qos::Reliability::BestEffort;
        assert_eq!(record_depth(&topic("auv_msgs/msg/Reward", reliable)), 1000);
        assert_eq!(
            record_depth(&topic("auv_msgs/msg/Reward", best_effort)),
            100
        );
        assert_eq!(record_depth(&topic("sensor_msgs/msg/Image", reliable)), 100);
        assert_eq!(
            record_depth(&topic("sensor_msgs/msg/PointCloud2", reliable)),
            100
        );
    }
}
