//! An on/off switch served as a pair of std_srvs/Trigger services: COLA2's
//! controller/enable_thrusters and disable_thrusters (girona_sim standing in for the
//! controller), and policy_node's own ~/enable_thrusters and ~/disable_thrusters.

use crate::{RosNode, RuntimeError, ServiceServer};
use auv_msgs::std_srvs::{Trigger, TriggerResponse};

/// The two services of one switch.
pub struct Switch {
    on: ServiceServer<Trigger>,
    off: ServiceServer<Trigger>,
}

impl Switch {
    /// Serves `on` and `off` (names resolved under the node).
    pub fn new(node: &mut RosNode, on: &str, off: &str) -> Result<Switch, RuntimeError> {
        Ok(Switch {
            on: node.service_server(on)?,
            off: node.service_server(off)?,
        })
    }

    /// Answers every call waiting now, in order per service (`on` first), with
    /// `set(true)` for `on` and `set(false)` for `off`: the line `set` returns is the
    /// caller's answer. Never blocks.
    pub fn serve(&self, mut set: impl FnMut(bool) -> String) -> Result<(), RuntimeError> {
        for (server, on) in [(&self.on, true), (&self.off, false)] {
            server.serve_pending(|_| TriggerResponse {
                success: true,
                message: set(on),
            })?;
        }
        Ok(())
    }
}
