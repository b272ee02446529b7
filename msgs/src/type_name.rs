//! Split form of a ROS type name (`pkg/msg/Type`).

/// A ROS interface name split into package, namespace (`msg` or `srv`) and type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeName {
    pub package: &'static str,
    pub namespace: &'static str,
    pub name: &'static str,
}

impl TypeName {
    /// Splits `pkg/ns/Type`; a two-part `pkg/Type` gets namespace `msg`. Only used on
    /// the compile-time names of this crate, each of which a test checks.
    pub(crate) fn parse(full: &'static str) -> TypeName {
        let mut parts = full.split('/');
        let package = parts.next().unwrap_or_default();
        let second = parts.next().unwrap_or_default();
        match parts.next() {
            Some(name) => TypeName {
                package,
                namespace: second,
                name,
            },
            None => TypeName {
                package,
                namespace: "msg",
                name: second,
            },
        }
    }

    /// DDS topic type name as rmw writes it, e.g. `sensor_msgs::msg::dds_::LaserScan_`.
    pub fn dds_type(&self) -> String {
        format!("{}::{}::dds_::{}_", self.package, self.namespace, self.name)
    }
}

impl std::fmt::Display for TypeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}/{}", self.package, self.namespace, self.name)
    }
}
