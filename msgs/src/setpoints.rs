//! thrusters/setpoints: a `std_msgs/Float64MultiArray`, so any ROS tool (rclpy teleop,
//! `ros2 topic pub`) can drive the vehicle. Lockstep runs also need the stamp of the
//! observation a command answers; it travels in the label of the array's single
//! dimension, `thrusters@<sec>.<nanosec, 9 digits>`. Any other label (or no layout)
//! is an unstamped command. On a COLA2 graph the same setpoints go out as
//! `cola2_msgs/Setpoints`, whose header carries the stamp.

use crate::builtin_interfaces::Time;
use crate::std_msgs::{Float64MultiArray, Header};

/// Label prefix of the stamped form.
pub const LABEL: &str = "thrusters";

/// Thruster setpoints with the stamp of the observation they answer, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Setpoints {
    pub stamp: Option<Time>,
    pub values: Vec<f64>,
}

impl Setpoints {
    pub fn to_msg(&self) -> Float64MultiArray {
        let label = match self.stamp {
            Some(t) => format!("{LABEL}@{}.{:09}", t.sec, t.nanosec),
            None => LABEL.to_owned(),
        };
        Float64MultiArray::vector(&label, self.values.clone())
    }

    /// As COLA2's controller/thruster_setpoints, stamped with the observation it
    /// answers, or `now` when it answers none (a fail-safe zero: COLA2 drops setpoints
    /// stamped more than a second ago).
    pub fn to_cola2(&self, frame_id: &str, now: Time) -> crate::cola2_msgs::Setpoints {
        crate::cola2_msgs::Setpoints {
            header: Header::new(self.stamp.unwrap_or(now), frame_id),
            setpoints: self.values.clone(),
        }
    }

    /// Reads the values and the stamp (if the label carries a well-formed one).
    pub fn from_msg(msg: &Float64MultiArray) -> Setpoints {
        let stamp = msg
            .layout
            .dim
            .first()
            .and_then(|d| d.label.strip_prefix(LABEL)?.strip_prefix('@'))
            .and_then(parse_stamp);
        Setpoints {
            stamp,
            values: msg.data.clone(),
        }
    }
}

fn parse_stamp(text: &str) -> Option<Time> {
    let (sec, nanosec) = text.split_once('.')?;
    if nanosec.len() != 9 {
        return None;
    }
    let nanosec: u32 = nanosec.parse().ok()?;
    (nanosec < 1_000_000_000).then_some(Time {
        sec: sec.parse().ok()?,
        nanosec,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamped_round_trip() {
        let s = Setpoints {
            stamp: Some(Time {
                sec: 12,
                nanosec: 300_000_000,
            }),
            values: vec![0.5, 0.5, 0.0, 0.0, -1.0],
        };
        let msg = s.to_msg();
        assert_eq!(msg.layout.dim[0].label, "thrusters@12.300000000");
        assert_eq!(msg.layout.dim[0].size, 5);
        assert_eq!(Setpoints::from_msg(&msg), s);
    }

    #[test]
    fn other_labels_are_unstamped() {
        for label in [
            "",
            "thrusters",
            "thrusters@x.y",
            "thrusters@1.5",
            "other@1.000000000",
        ] {
            let msg = Float64MultiArray::vector(label, vec![0.0; 5]);
            assert_eq!(Setpoints::from_msg(&msg).stamp, None, "{label}");
        }
        let bare = Float64MultiArray {
            data: vec![1.0],
            ..Default::default()
        };
        assert_eq!(Setpoints::from_msg(&bare).stamp, None);
    }
}
