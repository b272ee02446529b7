//! How a DVL ping counts: a ping without bottom lock (NaN velocities, as girona_sim
//! flags it) is read through the last valid ping for up to [`DVL_HOLD_S`]; past
//! that the velocity is lost. policy_node, reward_node and the trainer's
//! environments read the DVL through this one rule.

use crate::hold::{Held, LastValid};
use auv_msgs::geometry_msgs::TwistStamped;

/// How long the last valid DVL velocity stands in for pings without bottom lock, s:
/// ten pings at 10 Hz, about 0.5 m of travel at the vehicle's cruise speed.
pub const DVL_HOLD_S: f64 = 1.0;

/// The DVL velocity is lost.
#[derive(Debug, Clone, PartialEq)]
pub struct DvlLost {
    /// The last valid ping's stamp, if one came since the episode started, ns.
    pub since_ns: Option<u64>,
}

impl DvlLost {
    /// Names `topic` and how long it has been without bottom lock at `stamp_ns`.
    pub fn describe(&self, topic: &str, stamp_ns: u64) -> String {
        match self.since_ns {
            Some(at) => format!(
                "{topic}: no bottom lock for {:.2} s (velocities are held for {DVL_HOLD_S} s)",
                stamp_ns.saturating_sub(at) as f64 * 1e-9
            ),
            None => format!("{topic}: no bottom lock since the episode started"),
        }
    }
}

/// The DVL hold of one vehicle: surge and sway, m/s.
#[derive(Debug, Clone)]
pub struct DvlHold {
    hold: LastValid<[f64; 2]>,
}

impl Default for DvlHold {
    fn default() -> DvlHold {
        DvlHold {
            hold: LastValid::new((DVL_HOLD_S * 1e9) as u64),
        }
    }
}

impl DvlHold {
    /// A new episode: nothing of the last one is held over.
    pub fn reset(&mut self) {
        self.hold.reset();
    }

    /// The surge and sway at `stamp_ns` from a ping's (none: no bottom lock).
    pub fn velocity(&mut self, stamp_ns: u64, ping: Option<[f64; 2]>) -> Result<[f64; 2], DvlLost> {
        match self.hold.update(stamp_ns, ping) {
            Held::Valid(v) | Held::Held { value: v, .. } => Ok(v),
            Held::Lost { since_ns } => Err(DvlLost { since_ns }),
        }
    }

    /// The surge and sway of a dvl/twist message.
    pub fn of_twist(&mut self, twist: &TwistStamped) -> Result<[f64; 2], DvlLost> {
        let stamp = twist.header.stamp.to_nanos().max(0) as u64;
        self.velocity(stamp, ping(twist))
    }
}

/// A dvl/twist message's surge and sway, none when it is flagged without bottom
/// lock (a NaN linear velocity).
pub fn ping(twist: &TwistStamped) -> Option<[f64; 2]> {
    let l = &twist.twist.linear;
    (!(l.x.is_nan() || l.y.is_nan() || l.z.is_nan())).then_some([l.x, l.y])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lost_ping_reads_the_last_velocity_until_the_hold_runs_out() {
        let mut d = DvlHold::default();
        let ms = |k: u64| k * 100_000_000;
        assert_eq!(d.velocity(ms(0), Some([0.5, 0.1])), Ok([0.5, 0.1]));
        for k in 1..=10 {
            assert_eq!(d.velocity(ms(k), None), Ok([0.5, 0.1]), "ping {k}");
        }
        let lost = d.velocity(ms(11), None).unwrap_err();
        assert_eq!(
            lost.describe("dvl/twist", ms(11)),
            "dvl/twist: no bottom lock for 1.10 s (velocities are held for 1 s)"
        );
        d.reset();
        let lost = d.velocity(ms(12), None).unwrap_err();
        assert_eq!(
            lost.describe("dvl/twist", ms(12)),
            "dvl/twist: no bottom lock since the episode started"
        );
    }

    #[test]
    fn a_nan_velocity_is_a_ping_without_bottom_lock() {
        let mut t = TwistStamped::default();
        t.twist.linear.x = 0.4;
        assert_eq!(ping(&t), Some([0.4, 0.0]));
        t.twist.linear.z = f64::NAN;
        assert_eq!(ping(&t), None);
    }
}
