//! std_srvs: the Trigger service (e.g. pause/resume of bag playback, simulator reset).

use crate::{RosMessage, TypeName, ros_message};
use serde::{Deserialize, Serialize};

/// A ROS 2 service type: which request and response messages it pairs, under which
/// `pkg/srv/Type` name (the DDS topic types and `ros2 service type` derive from it).
/// Lives with the message types so nodes and tools name services without DDS.
pub trait RosService: 'static {
    /// Full ROS type name, `pkg/srv/Type`; the request and response are
    /// `pkg/srv/Type_Request` and `pkg/srv/Type_Response`.
    const TYPE_NAME: &'static str;
    type Request: RosMessage;
    type Response: RosMessage;

    /// Package, namespace and type of [`Self::TYPE_NAME`].
    fn type_name() -> TypeName {
        TypeName::parse(Self::TYPE_NAME)
    }
}

/// `std_srvs/srv/Trigger`: an empty request, a success flag and a message back. A type
/// marker only (never instantiated), naming the service in `service_server::<Trigger>`.
#[derive(Debug, Clone, Copy)]
pub enum Trigger {}

impl RosService for Trigger {
    const TYPE_NAME: &'static str = "std_srvs/srv/Trigger";
    type Request = TriggerRequest;
    type Response = TriggerResponse;
}

/// Trigger has an empty request; rosidl gives empty structures one dummy byte.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// Not a field of the `.srv`, so JSON and Python views of the request omit it.
    #[serde(default)]
    pub structure_needs_at_least_one_member: u8,
}
ros_message!(TriggerRequest, "std_srvs/srv/Trigger_Request");

#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}
ros_message!(TriggerResponse, "std_srvs/srv/Trigger_Response");

#[cfg(test)]
mod tests {
    use super::*;

    /// The request and response names must be the service name plus the suffixes
    /// rosidl adds, or DDS topic types would not match rclpy's.
    fn names_agree<S: RosService>() {
        let t = S::type_name();
        assert_eq!(t.namespace, "srv");
        assert_eq!(
            S::Request::TYPE_NAME,
            format!("{}_Request", S::TYPE_NAME),
            "{}",
            S::TYPE_NAME
        );
        assert_eq!(
            S::Response::TYPE_NAME,
            format!("{}_Response", S::TYPE_NAME),
            "{}",
            S::TYPE_NAME
        );
    }

    #[test]
    fn service_names_agree_with_their_messages() {
        names_agree::<Trigger>();
        assert_eq!(Trigger::type_name().package, "std_srvs");
        assert_eq!(Trigger::type_name().name, "Trigger");
    }
}
