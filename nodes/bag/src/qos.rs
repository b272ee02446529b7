//! QoS profiles as rosbag2 stores them: the publishers' offered profiles of a topic,
//! in each MCAP channel's `offered_qos_profiles` (a YAML string) and in metadata.yaml
//! (a YAML list, from version 9). Version 9 names the policies (`keep_last`,
//! `reliable`, ...); older bags use rmw's enum integers, which we also read.

use serde::{Deserialize, Deserializer, Serialize};

/// rmw history policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum History {
    SystemDefault,
    KeepLast,
    KeepAll,
    Unknown,
}

/// rmw reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    SystemDefault,
    Reliable,
    BestEffort,
    Unknown,
    BestAvailable,
}

/// rmw durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    SystemDefault,
    TransientLocal,
    Volatile,
    Unknown,
    BestAvailable,
}

/// rmw liveliness policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Liveliness {
    SystemDefault,
    Automatic,
    ManualByNode,
    ManualByTopic,
    Unknown,
    BestAvailable,
}

/// Accepts a version-9 name or a pre-9 rmw enum integer (index into `names`).
fn policy<'de, D: Deserializer<'de>, T: Copy>(
    d: D,
    names: &[(&str, T)],
    unknown: T,
) -> Result<T, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Raw {
        Int(i64),
        Name(String),
    }
    Ok(match Raw::deserialize(d)? {
        Raw::Int(i) => usize::try_from(i)
            .ok()
            .and_then(|i| names.get(i))
            .map_or(unknown, |(_, p)| *p),
        Raw::Name(s) => names
            .iter()
            .find(|(n, _)| *n == s)
            .map_or(unknown, |(_, p)| *p),
    })
}

macro_rules! policy_de {
    ($ty:ident, $unknown:ident, [$($name:literal => $variant:ident),*]) => {
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                policy(d, &[$(($name, $ty::$variant)),*], $ty::$unknown)
            }
        }
    };
}

// Order = rmw enum values, so integers of version <= 8 index the same list.
policy_de!(History, Unknown, ["system_default" => SystemDefault, "keep_last" => KeepLast,
    "keep_all" => KeepAll, "unknown" => Unknown]);
policy_de!(Reliability, Unknown, ["system_default" => SystemDefault, "reliable" => Reliable,
    "best_effort" => BestEffort, "unknown" => Unknown, "best_available" => BestAvailable]);
policy_de!(Durability, Unknown, ["system_default" => SystemDefault,
    "transient_local" => TransientLocal, "volatile" => Volatile, "unknown" => Unknown,
    "best_available" => BestAvailable]);
policy_de!(Liveliness, Unknown, ["system_default" => SystemDefault, "automatic" => Automatic,
    "manual_by_node" => ManualByNode, "manual_by_topic" => ManualByTopic,
    "unknown" => Unknown, "best_available" => BestAvailable]);

/// An rmw duration; `RmwTime::INFINITE` is `RMW_DURATION_INFINITE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RmwTime {
    pub sec: u64,
    pub nsec: u64,
}

impl RmwTime {
    pub const INFINITE: RmwTime = RmwTime {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
    pub const ZERO: RmwTime = RmwTime { sec: 0, nsec: 0 };

    fn yaml(&self, key: &str, out: &mut String) {
        out.push_str(&format!(
            "  {key}:\n    sec: {}\n    nsec: {}\n",
            self.sec, self.nsec
        ));
    }
}

/// One offered QoS profile, field for field as rosbag2 writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    pub history: History,
    pub depth: u64,
    pub reliability: Reliability,
    pub durability: Durability,
    pub deadline: RmwTime,
    pub lifespan: RmwTime,
    pub liveliness: Liveliness,
    pub liveliness_lease_duration: RmwTime,
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// What a default rclcpp/rclpy publisher offers: reliable, volatile, keep last 10,
    /// no deadline, lifespan or lease.
    pub fn publisher_default() -> QosProfile {
        QosProfile {
            history: History::KeepLast,
            depth: 10,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: RmwTime::INFINITE,
            lifespan: RmwTime::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: RmwTime::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    fn yaml_item(&self, out: &mut String) {
        out.push_str(&format!("- history: {}\n", name(&self.history)));
        out.push_str(&format!("  depth: {}\n", self.depth));
        out.push_str(&format!("  reliability: {}\n", name(&self.reliability)));
        out.push_str(&format!("  durability: {}\n", name(&self.durability)));
        self.deadline.yaml("deadline", out);
        self.lifespan.yaml("lifespan", out);
        out.push_str(&format!("  liveliness: {}\n", name(&self.liveliness)));
        self.liveliness_lease_duration
            .yaml("liveliness_lease_duration", out);
        out.push_str(&format!(
            "  avoid_ros_namespace_conventions: {}\n",
            self.avoid_ros_namespace_conventions
        ));
    }
}

/// A policy's YAML name through serde, so written and parsed names cannot differ.
fn name<T: Serialize>(policy: &T) -> String {
    serde_yaml_ng::to_string(policy)
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|_| "unknown".to_owned())
}

/// The channel-metadata string: what yaml-cpp's `YAML::Dump` gives for rosbag2's
/// profile list (an empty list dumps as `[]`).
pub fn to_yaml_string(profiles: &[QosProfile]) -> String {
    if profiles.is_empty() {
        return "[]".to_owned();
    }
    let mut out = String::new();
    for p in profiles {
        p.yaml_item(&mut out);
    }
    out.truncate(out.trim_end().len());
    out
}

/// Parses a channel's `offered_qos_profiles` string (any version); empty means none.
pub fn from_yaml_string(text: &str) -> Result<Vec<QosProfile>, serde_yaml_ng::Error> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    serde_yaml_ng::from_str(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_round_trips_and_has_rosbag2_layout() {
        let p = QosProfile::publisher_default();
        let text = to_yaml_string(&[p]);
        assert!(text.starts_with("- history: keep_last\n  depth: 10\n  reliability: reliable\n"));
        assert!(text.contains("  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"));
        assert!(text.ends_with("avoid_ros_namespace_conventions: false"));
        assert_eq!(from_yaml_string(&text).unwrap(), vec![p]);
        assert_eq!(from_yaml_string("").unwrap(), vec![]);
        assert_eq!(to_yaml_string(&[]), "[]");
    }

    #[test]
    fn version_8_integers_are_read() {
        let v8 = "- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let p = from_yaml_string(v8).unwrap()[0];
        assert_eq!(p.history, History::KeepLast);
        assert_eq!(p.reliability, Reliability::BestEffort);
        assert_eq!(p.durability, Durability::TransientLocal);
        assert_eq!(p.liveliness, Liveliness::Automatic);
    }
}
