//! std_srvs: the Trigger service (e.g. pause/resume of bag playback).

use crate::ros_message;
use serde::{Deserialize, Serialize};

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
