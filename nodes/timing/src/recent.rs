//! The newest messages of one input by stamp, each with the time it arrived: a core
//! that decides on one topic (a scan, a frame) matches the other inputs of that
//! message's stamp, so lockstep runs use the state of the same step whatever order the
//! middleware delivers topics in, and a watchdog can tell a stale input. "Newest" is by
//! stamp: a message overtaken in transit (stamped before the one held, arriving within
//! [`OVERTAKEN_WITHIN`] of it) is dropped, so a late message never replaces a newer
//! state; stamps that go back for longer are a restarted clock and are taken.

use auv_msgs::Stamped;
use auv_msgs::builtin_interfaces::Time;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How long after a message one stamped earlier counts as overtaken, not as a
/// restarted clock (a restarted simulator takes longer than this to publish again).
pub const OVERTAKEN_WITHIN: Duration = Duration::from_secs(1);

/// Messages of an input a core holds for the step it decides on. A live vehicle at
/// 10 Hz needs a few; a bag of a lockstep run plays at its recorded pace (hundreds of
/// steps per wall-clock second), where a consumer stalled for a second by a loaded
/// machine falls hundreds of messages behind its other inputs and must still find
/// the ones of its stamp.
pub const SYNC_HISTORY: usize = 1024;

/// Whether a message stamped `stamp` arriving at `now` replaces the held one,
/// stamped `held` and arrived at `held_at`: newer, or older by a restarted clock.
pub fn supersedes(held: Option<(Time, Instant)>, stamp: Time, now: Instant) -> bool {
    held.is_none_or(|(held, held_at)| {
        stamp >= held || now.saturating_duration_since(held_at) > OVERTAKEN_WITHIN
    })
}

/// The newest messages of a topic by stamp, oldest first, each with when it came.
#[derive(Debug, Clone)]
pub struct Recent<M> {
    messages: VecDeque<(M, Instant)>,
    keep: usize,
}

impl<M: Stamped> Recent<M> {
    /// Holds the newest `keep` messages (at least 1).
    pub fn new(keep: usize) -> Recent<M> {
        let keep = keep.max(1);
        Recent {
            messages: VecDeque::with_capacity(keep),
            keep,
        }
    }

    /// `m` arrived at `now`: kept unless a newer message is already held; a restarted
    /// clock forgets the messages of the old one.
    pub fn offer(&mut self, m: M, now: Instant) {
        let held = self.messages.back().map(|(h, at)| (h.stamp(), *at));
        if !supersedes(held, m.stamp(), now) {
            return;
        }
        if held.is_some_and(|(stamp, _)| m.stamp() < stamp) {
            self.messages.clear();
        }
        if self.messages.len() == self.keep {
            self.messages.pop_front();
        }
        self.messages.push_back((m, now));
    }

    /// The newest message received, however old.
    pub fn newest(&self) -> Option<&M> {
        self.messages.back().map(|(m, _)| m)
    }

    /// Whether the newest message is stamped at or after `stamp` (the input has
    /// caught up with that step).
    pub fn reached(&self, stamp: Time) -> bool {
        self.newest()
            .is_some_and(|m| m.stamp().to_nanos() >= stamp.to_nanos())
    }

    /// How many held messages are stamped before `nanos`, or at it when `inclusive`:
    /// a binary search, as [`Recent::offer`] keeps them in stamp order and a core
    /// looks up every step in up to [`SYNC_HISTORY`] of them.
    fn count_before(&self, nanos: i64, inclusive: bool) -> usize {
        self.messages.partition_point(|(m, _)| {
            let s = m.stamp().to_nanos();
            s < nanos || (inclusive && s == nanos)
        })
    }

    /// The held message stamped closest to `stamp` (the earlier of two equally
    /// close), within `tolerance`.
    pub fn closest(&self, stamp: Time, tolerance: Duration) -> Option<&M> {
        let target = stamp.to_nanos();
        let dt = |k: usize| (self.messages[k].0.stamp().to_nanos() - target).unsigned_abs();
        let after = self.count_before(target, false);
        // The first of the messages stamped just before, as the earlier wins a tie.
        let before = after.checked_sub(1).map(|k| {
            let s = self.messages[k].0.stamp().to_nanos();
            self.count_before(s, false)
        });
        let after = (after < self.messages.len()).then_some(after);
        let k = match (before, after) {
            (Some(b), Some(a)) if dt(a) < dt(b) => a,
            (Some(b), _) => b,
            (None, a) => a?,
        };
        (dt(k) <= tolerance.as_nanos() as u64).then(|| &self.messages[k].0)
    }

    /// The newest message if it arrived within `timeout` of `now`.
    pub fn fresh(&self, timeout: Duration, now: Instant) -> Option<&M> {
        self.messages
            .back()
            .filter(|(_, at)| now.saturating_duration_since(*at) <= timeout)
            .map(|(m, _)| m)
    }

    /// The message of the step stamped `stamp`: the newest held stamped at or before
    /// it (one of a later step, held because it overtook the step's own, is not the
    /// step's state), else the earliest held; if it is stamped at the step it belongs
    /// to it however long ago it arrived (lockstep runs wait as long as they need),
    /// otherwise only if it arrived within `timeout` of `now`.
    pub fn fresh_for(&self, stamp: Time, timeout: Duration, now: Instant) -> Option<&M> {
        let target = stamp.to_nanos();
        let k = self.count_before(target, true).saturating_sub(1);
        let (m, at) = self.messages.get(k)?;
        let recent = now.saturating_duration_since(*at) <= timeout;
        (m.stamp().to_nanos() >= target || recent).then_some(m)
    }

    /// Why the input on `topic` is not fresh at `now`, for a watchdog's warning.
    pub fn why_stale(&self, topic: &str, now: Instant) -> String {
        match self.messages.back() {
            None => format!("{topic}: nothing received yet"),
            Some((_, at)) => format!(
                "{topic}: last message {:.2} s ago",
                now.saturating_duration_since(*at).as_secs_f64()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct At(Time);

    impl Stamped for At {
        fn stamp(&self) -> Time {
            self.0
        }
    }

    fn ms(m: i64) -> Time {
        Time::from_nanos(m * 1_000_000)
    }

    #[test]
    fn a_consumer_behind_the_state_finds_the_message_of_its_stamp() {
        let t = Instant::now();
        let mut r = Recent::new(4);
        for k in 0..6 {
            r.offer(At(ms(100 * k)), t);
        }
        // 0.0 and 0.1 s fell out; 0.2 .. 0.5 s are held.
        assert_eq!(r.newest().map(|m| m.0), Some(ms(500)));
        let tol = Duration::from_millis(30);
        assert_eq!(r.closest(ms(300), tol).map(|m| m.0), Some(ms(300)));
        assert_eq!(r.closest(ms(220), tol).map(|m| m.0), Some(ms(200)));
        assert!(
            r.closest(ms(100), tol).is_none(),
            "older than anything held"
        );
        assert_eq!(
            r.closest(ms(250), Duration::from_millis(50)).map(|m| m.0),
            Some(ms(200)),
            "a tie goes to the earlier"
        );
        // A restarted clock forgets the old one's messages.
        r.offer(At(ms(0)), t + OVERTAKEN_WITHIN * 2);
        assert_eq!(r.messages.len(), 1);
        assert!(r.closest(ms(300), tol).is_none());
    }

    #[test]
    fn an_overtaken_message_is_dropped_and_a_restarted_clock_is_taken() {
        let t = Instant::now();
        let stamp = |s: i32| Time { sec: s, nanosec: 0 };
        assert!(supersedes(None, stamp(5), t));
        let held = Some((stamp(5), t));
        assert!(supersedes(held, stamp(6), t + Duration::from_millis(1)));
        assert!(
            supersedes(held, stamp(5), t),
            "the same stamp again (a repeat) is taken"
        );
        assert!(
            !supersedes(held, stamp(4), t + Duration::from_millis(50)),
            "overtaken"
        );
        assert!(
            supersedes(
                held,
                stamp(0),
                t + OVERTAKEN_WITHIN + Duration::from_millis(1)
            ),
            "a clock that restarted"
        );
    }

    #[test]
    fn an_input_is_fresh_for_its_own_step_however_late_and_otherwise_by_arrival() {
        let t = Instant::now();
        let timeout = Duration::from_millis(500);
        let mut r = Recent::new(1);
        assert!(r.fresh_for(ms(0), timeout, t).is_none());
        assert_eq!(
            r.why_stale("dvl/twist", t),
            "dvl/twist: nothing received yet"
        );
        r.offer(At(ms(100)), t);
        assert!(r.reached(ms(100)) && !r.reached(ms(200)));
        let late = t + Duration::from_secs(2);
        assert!(
            r.fresh_for(ms(100), timeout, late).is_some(),
            "the step's own stamp, however long ago it came"
        );
        assert!(
            r.fresh_for(ms(200), timeout, t).is_some(),
            "arrived just now"
        );
        assert!(r.fresh_for(ms(200), timeout, late).is_none(), "stale");
        assert!(r.fresh(timeout, late).is_none());
        // A later step's message, held beside the step's own, is not the step's.
        let mut r = Recent::new(4);
        r.offer(At(ms(100)), t);
        r.offer(At(ms(200)), t);
        assert_eq!(
            r.fresh_for(ms(100), timeout, late).map(|m| m.0),
            Some(ms(100))
        );
        assert_eq!(r.fresh_for(ms(150), timeout, t).map(|m| m.0), Some(ms(100)));
        assert_eq!(r.fresh_for(ms(50), timeout, t).map(|m| m.0), Some(ms(100)));
        assert_eq!(
            r.why_stale("dvl/twist", late),
            "dvl/twist: last message 2.00 s ago"
        );
    }
}
