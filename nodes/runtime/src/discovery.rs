//! The ROS environment that selects the DDS domain and discovery range, and the
//! context built from it. ros2-client's `Context::new()` ignores both, so every node
//! goes through [`create_context`].

use ros2_client::Context;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use std::net::{IpAddr, Ipv4Addr};

/// Why the ROS environment variables could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EnvError {
    #[error("ROS_DOMAIN_ID={0:?} is not an integer in 0..=232")]
    DomainId(String),
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE={0:?} is not one of SUBNET, LOCALHOST, OFF, SYSTEM_DEFAULT"
    )]
    Range(String),
    #[error("{0}")]
    RecvDelay(String),
}

/// Where discovery may find peers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only processes on this machine, over loopback.
    Localhost,
    /// Every interface (the ROS default).
    Subnet,
}

/// Domain and discovery range as rmw reads them from the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RosEnv {
    pub domain_id: u16,
    pub range: DiscoveryRange,
}

impl RosEnv {
    /// From the process environment.
    pub fn from_env() -> Result<RosEnv, EnvError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// From any variable lookup (tests pass a map). `ROS_AUTOMATIC_DISCOVERY_RANGE`
    /// wins over the older `ROS_LOCALHOST_ONLY=1`; OFF is treated as LOCALHOST, the
    /// narrowest range we can offer.
    pub fn from_lookup(var: impl Fn(&str) -> Option<String>) -> Result<RosEnv, EnvError> {
        let domain_id = match var("ROS_DOMAIN_ID").filter(|s| !s.trim().is_empty()) {
            None => 0,
            Some(s) => s
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(EnvError::DomainId(s))?,
        };
        let range = match var("ROS_AUTOMATIC_DISCOVERY_RANGE").filter(|s| !s.is_empty()) {
            Some(s) => match s.to_ascii_uppercase().as_str() {
                "LOCALHOST" | "OFF" => DiscoveryRange::Localhost,
                "SUBNET" | "SYSTEM_DEFAULT" => DiscoveryRange::Subnet,
                _ => return Err(EnvError::Range(s)),
            },
            None if var("ROS_LOCALHOST_ONLY").as_deref() == Some("1") => DiscoveryRange::Localhost,
            None => DiscoveryRange::Subnet,
        };
        Ok(RosEnv { domain_id, range })
    }
}

/// A ROS context on the environment's domain; with a localhost range, discovery and
/// multicast use only the loopback interface.
pub fn create_context(env: RosEnv) -> Result<Context, ros2_client::CreateError> {
    let builder = DomainParticipantBuilder::new(env.domain_id);
    let builder = match env.range {
        DiscoveryRange::Localhost => builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]),
        DiscoveryRange::Subnet => builder,
    };
    Context::from_domain_participant(builder.build()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> Result<RosEnv, EnvError> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        RosEnv::from_lookup(|k| map.get(k).cloned())
    }

    #[test]
    fn defaults_and_overrides() {
        assert_eq!(
            env(&[]),
            Ok(RosEnv {
                domain_id: 0,
                range: DiscoveryRange::Subnet
            })
        );
        let e = env(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap();
        assert_eq!(
            e,
            RosEnv {
                domain_id: 42,
                range: DiscoveryRange::Localhost
            }
        );
        let e = env(&[
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
            ("ROS_LOCALHOST_ONLY", "1"),
        ]);
        assert_eq!(e.unwrap().range, DiscoveryRange::Subnet);
        assert_eq!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "localhost")])
                .unwrap()
                .range,
            DiscoveryRange::Localhost
        );
    }

    #[test]
    fn bad_values_are_named() {
        assert_eq!(
            env(&[("ROS_DOMAIN_ID", "300")]),
            Err(EnvError::DomainId("300".into()))
        );
        assert_eq!(
            env(&[("ROS_DOMAIN_ID", "x")]),
            Err(EnvError::DomainId("x".into()))
        );
        assert_eq!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")]),
            Err(EnvError::Range("LAN".into()))
        );
    }
}
