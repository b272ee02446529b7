//! policy_node's `output:=body_velocity_req`: each decision as a COLA2 body-velocity
//! request (`controller/body_velocity_req`) rather than raw thruster setpoints, so
//! COLA2's controller, with its own priorities and limits, flies it. The Girona 500's
//! surge pair gives the request: their mean is the surge command and half their
//! difference the yaw command, each scaled by the steady velocity that full thrust
//! reaches (a linear map: exact for surge, whose thrust and damping are both
//! quadratic; for yaw, where linear damping weighs more, half a command asks for more
//! than half-thrust's steady rate). Axes the policy does not drive (sway, heave, roll,
//! pitch) are disabled, as raw setpoints leave them unforced, and a zero decision (a
//! fail-safe or a safety cut) disables every axis: zero force, not "hold still".

use crate::contract::ActionMeta;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cola2_msgs::{BodyVelocityReq, Bool6Axis, GoalDescriptor};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Header;

/// Indices of the Girona 500's thrusters in the setpoints (docs/policy_contract.md).
const SURGE_PORT: usize = 0;
const SURGE_STARBOARD: usize = 1;

/// The request's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocitySettings {
    /// Surge at full surge command (both surge thrusters at 1), m/s.
    pub full_surge_m_s: f64,
    /// Turn rate at full yaw command (port -1, starboard +1: a turn to port), rad/s.
    pub full_yaw_rate_rad_s: f64,
    /// COLA2's GoalDescriptor: who asks, and how urgently.
    pub requester: String,
    pub priority: u32,
}

impl Default for VelocitySettings {
    /// The Girona 500 of `vehicles/girona500.yaml` in still water (measured with
    /// girona_sim's dynamics: tests/tests/velocity_output.rs checks them).
    fn default() -> VelocitySettings {
        VelocitySettings {
            full_surge_m_s: 1.44,
            full_yaw_rate_rad_s: 0.54,
            requester: "policy_node".to_owned(),
            priority: GoalDescriptor::PRIORITY_NORMAL,
        }
    }
}

/// Why a model's actions cannot go out as velocity requests: they drive a thruster
/// other than the surge pair.
pub fn check_mapping(mapping: &ActionMeta) -> Result<(), String> {
    let others = ["heave_bow", "heave_stern", "sway"];
    for (i, row) in mapping
        .thrusters
        .iter()
        .enumerate()
        .skip(SURGE_STARBOARD + 1)
    {
        if row.iter().any(|w| *w != 0.0) {
            return Err(format!(
                "output:=body_velocity_req flies surge and yaw only, and this model's actions \
                 drive the {} thruster: use output:=cola2_setpoints",
                others.get(i - SURGE_STARBOARD - 1).unwrap_or(&"other")
            ));
        }
    }
    Ok(())
}

/// The request for setpoints `s`, stamped with the observation they answer (or
/// `now`), in COLA2's FRD axes (yaw rate positive to starboard).
pub fn request(
    settings: &VelocitySettings,
    s: &Setpoints,
    frame_id: &str,
    now: Time,
) -> BodyVelocityReq {
    let (port, starboard) = (s.values[SURGE_PORT], s.values[SURGE_STARBOARD]);
    let idle = s.values.iter().all(|v| *v == 0.0);
    let mut m = BodyVelocityReq {
        header: Header::new(s.stamp.unwrap_or(now), frame_id),
        goal: GoalDescriptor {
            requester: settings.requester.clone(),
            priority: settings.priority,
        },
        disable_axis: Bool6Axis {
            x: idle,
            y: true,
            z: true,
            roll: true,
            pitch: true,
            yaw: idle,
        },
        ..BodyVelocityReq::default()
    };
    if !idle {
        m.twist.linear.x = settings.full_surge_m_s * (port + starboard) / 2.0;
        m.twist.angular.z = -settings.full_yaw_rate_rad_s * (starboard - port) / 2.0;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setpoints(values: [f64; 5]) -> Setpoints {
        Setpoints {
            stamp: Some(Time { sec: 3, nanosec: 0 }),
            values: values.to_vec(),
        }
    }

    #[test]
    fn surge_and_a_turn_to_port_become_frd_velocities() {
        let s = VelocitySettings::default();
        let m = request(
            &s,
            &setpoints([0.2, 0.6, 0.0, 0.0, 0.0]),
            "g/base_link",
            Time::default(),
        );
        assert!((m.twist.linear.x - 1.44 * 0.4).abs() < 1e-12);
        assert!(
            (m.twist.angular.z + 0.54 * 0.2).abs() < 1e-12,
            "to port: negative in FRD"
        );
        assert_eq!(m.header.stamp, Time { sec: 3, nanosec: 0 });
        assert_eq!(
            (m.goal.requester.as_str(), m.goal.priority),
            ("policy_node", 10)
        );
        let d = m.disable_axis;
        assert!(!d.x && !d.yaw && d.y && d.z && d.roll && d.pitch);
    }

    #[test]
    fn zero_thrust_disables_every_axis() {
        let zero = Setpoints {
            stamp: None,
            values: vec![0.0; 5],
        };
        let now = Time { sec: 9, nanosec: 5 };
        let m = request(&VelocitySettings::default(), &zero, "g/base_link", now);
        let d = m.disable_axis;
        assert!(d.x && d.y && d.z && d.roll && d.pitch && d.yaw);
        assert_eq!(m.header.stamp, now);
    }

    #[test]
    fn a_model_driving_the_sway_thruster_is_refused() {
        let mut mapping = ActionMeta {
            names: vec!["surge".into(), "yaw".into()],
            thrusters: vec![
                vec![1.0, -1.0],
                vec![1.0, 1.0],
                vec![0.0; 2],
                vec![0.0; 2],
                vec![0.0; 2],
            ],
        };
        assert!(check_mapping(&mapping).is_ok());
        mapping.thrusters[4] = vec![0.0, 0.5];
        let e = check_mapping(&mapping).unwrap_err();
        assert!(e.contains("drive the sway thruster"), "{e}");
    }
}
