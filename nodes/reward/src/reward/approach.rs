//! The approach term's input, beyond the paper (beacon models): how far the beacon's
//! range shrank between consecutive fixes of the same pinger. The trainer's
//! environment and reward_node both fold their fixes through it, so the graph pays
//! the reward training paid.

/// Beacon fixes of the current target, folded into range closed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Approach {
    /// Stamp from which fixes are of the current target, ns.
    since_ns: u64,
    /// Range of the newest fix of the current target, m.
    last_range_m: Option<f64>,
    /// Range closed since the last [`Approach::take`], m.
    closed_m: f64,
}

impl Approach {
    pub fn new() -> Approach {
        Approach::default()
    }

    /// The target changed at `stamp_ns` (a waypoint reached): the next fix starts a
    /// new leg. What was closed towards the previous pinger is still to be taken.
    pub fn retarget(&mut self, stamp_ns: u64) {
        self.since_ns = stamp_ns;
        self.last_range_m = None;
    }

    /// A new episode from `stamp_ns`: the previous episode's progress is dropped.
    pub fn reset(&mut self, stamp_ns: u64) {
        self.retarget(stamp_ns);
        self.closed_m = 0.0;
    }

    /// A fix `range_m` from the pinger, stamped `stamp_ns`. One from before the
    /// current target (it arrived late) or not finite is ignored (returns false).
    pub fn fix(&mut self, stamp_ns: u64, range_m: f64) -> bool {
        if stamp_ns < self.since_ns || !range_m.is_finite() {
            return false;
        }
        if let Some(last) = self.last_range_m {
            self.closed_m += last - range_m;
        }
        self.last_range_m = Some(range_m);
        true
    }

    /// The range closed since the previous call, m (negative when the vehicle moved
    /// away); it telescopes over a leg to the distance closed, so noise does not add up.
    pub fn take(&mut self) -> f64 {
        std::mem::take(&mut self.closed_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telescopes_over_a_leg_and_restarts_on_a_new_target() {
        let mut a = Approach::new();
        assert!(a.fix(0, 10.0));
        assert_eq!(a.take(), 0.0, "a leg's first fix closes nothing");
        assert!(a.fix(100, 9.5));
        assert!(a.fix(200, 9.25));
        assert_eq!(a.take(), 0.75);
        assert!(a.fix(300, 9.5));
        assert_eq!(a.take(), -0.25, "moving away costs");
        a.retarget(300);
        assert!(!a.fix(250, 1.0), "a late fix of the previous pinger");
        assert!(a.fix(300, 20.0));
        assert_eq!(a.take(), 0.0, "the new pinger's first fix");
        assert!(!a.fix(400, f64::NAN));
        assert!(a.fix(400, 19.0));
        assert_eq!(a.take(), 1.0);
    }

    #[test]
    fn a_waypoint_keeps_what_was_closed_and_a_reset_drops_it() {
        let mut a = Approach::new();
        a.fix(0, 5.0);
        a.fix(100, 4.0);
        a.retarget(150);
        assert_eq!(a.take(), 1.0);
        a.fix(200, 8.0);
        a.fix(300, 7.0);
        a.reset(350);
        assert_eq!(a.take(), 0.0);
    }
}
