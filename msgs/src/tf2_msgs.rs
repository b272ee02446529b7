//! tf2_msgs: the message of /tf and /tf_static.

use crate::geometry_msgs::TransformStamped;
use crate::ros_message;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs/msg/TFMessage");
