//! How a DVL ping counts: a ping without bottom lock (NaN velocities, as girona_sim
//! flags it) is read through the last valid ping for up to [`DVL_HOLD_S`]; past
//! that the velocity is lost. Time is the pings' stamps, so a replay holds exactly as
//! the live run did. policy_node, reward_node and the trainer's environments read
//! the DVL through this one rule.

use auv_msgs::geometry_msgs::TwistStamped;

/// How long the last valid DVL velocity stands in for pings without bottom lock, s:
/// ten pings at 10 Hz, about 0.5 m of travel at the vehicle's cruise speed.
pub const DVL_HOLD_S: f64 = 1.0;
const DVL_HOLD_NS: u64 = (DVL_HOLD_S * 1e9) as u64;

/// The DVL velocity is lost at the ping stamped `at_ns`.
#[derive(Debug, Clone, PartialEq)]
pub struct DvlLost {
    pub at_ns: u64,
    /// The last valid ping's stamp, if one came since the episode started, ns.
    pub since_ns: Option<u64>,
}

impl DvlLost {
    /// Names `topic` and how long it has been without bottom lock.
    pub fn describe(&self, topic: &str) -> String {
        match self.since_ns {
            Some(since) => format!(
                "{topic}: no bottom lock for {:.2} s (velocities are held for {DVL_HOLD_S} s)",
                self.at_ns.saturating_sub(since) as f64 * 1e-9
            ),
            None => format!("{topic}: no bottom lock since the episode started"),
        }
    }
}

/// The last valid surge and sway of one vehicle's DVL (m/s) and its stamp (ns).
#[derive(Debug, Clone, Default)]
pub struct DvlHold {
    last: Option<(u64, [f64; 2])>,
}

impl DvlHold {
    /// A new episode: nothing of the last one is held over.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The surge and sway at `stamp_ns` from a ping's (none: no bottom lock); a stamp
    /// before the held one is a restarted clock and forgets it.
    pub fn velocity(&mut self, stamp_ns: u64, ping: Option<[f64; 2]>) -> Result<[f64; 2], DvlLost> {
        if self.last.is_some_and(|(at, _)| stamp_ns < at) {
            self.last = None;
        }
        if let Some(v) = ping {
            self.last = Some((stamp_ns, v));
            return Ok(v);
        }
        match self.last {
            Some((at, v)) if stamp_ns - at <= DVL_HOLD_NS => Ok(v),
            last => Err(DvlLost {
                at_ns: stamp_ns,
                since_ns: last.map(|(at, _)| at),
            }),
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

    const MS: u64 = 1_000_000;

    #[test]
    fn a_lost_ping_reads_the_last_velocity_until_the_hold_runs_out() {
        let mut d = DvlHold::default();
        let ms = |k: u64| k * 100 * MS;
        assert_eq!(d.velocity(ms(0), Some([0.5, 0.1])), Ok([0.5, 0.1]));
        for k in 1..=10 {
            assert_eq!(d.velocity(ms(k), None), Ok([0.5, 0.1]), "ping {k}");
        }
        let lost = d.velocity(ms(11), None).unwrap_err();
        assert_eq!(
            lost.describe("dvl/twist"),
            "dvl/twist: no bottom lock for 1.10 s (velocities are held for 1 s)"
        );
        assert_eq!(
            d.velocity(ms(12), Some([0.2, 0.0])),
            Ok([0.2, 0.0]),
            "recovers"
        );
        d.reset();
        let lost = d.velocity(ms(13), None).unwrap_err();
        assert_eq!(
            lost.describe("dvl/twist"),
            "dvl/twist: no bottom lock since the episode started"
        );
    }

    #[test]
    fn a_restarted_clock_holds_nothing_over() {
        let mut d = DvlHold::default();
        d.velocity(1200 * MS, Some([1.0, 0.0])).unwrap();
        assert_eq!(
            d.velocity(100 * MS, None),
            Err(DvlLost {
                at_ns: 100 * MS,
                since_ns: None
            })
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
