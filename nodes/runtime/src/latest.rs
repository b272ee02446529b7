//! The newest message of a secondary input, with its wall-clock arrival: a node
//! that decides on one topic (a scan, a frame) waits briefly for the other inputs of
//! that message's stamp, so lockstep runs use the state of the same step whatever
//! order DDS delivers the topics in, and a watchdog can tell a stale input. "Newest"
//! is by stamp: a message overtaken in transit (stamped before the one held, arriving
//! within [`OVERTAKEN_WITHIN`] of it) is dropped, so a late message never replaces a
//! newer state; stamps that go back for longer are a restarted clock and are taken.

use crate::{RuntimeError, Subscriber};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::{RosMessage, Stamped};
use std::time::{Duration, Instant};

/// How long after a message one stamped earlier counts as overtaken, not as a
/// restarted clock (a restarted simulator takes longer than this to publish again).
pub const OVERTAKEN_WITHIN: Duration = Duration::from_secs(1);

/// Whether a message stamped `stamp` arriving at `now` replaces the held one,
/// stamped `held` and arrived at `held_at`: newer, or older by a restarted clock.
pub fn supersedes(held: Option<(Time, Instant)>, stamp: Time, now: Instant) -> bool {
    held.is_none_or(|(held, held_at)| {
        stamp >= held || now.saturating_duration_since(held_at) > OVERTAKEN_WITHIN
    })
}

/// A subscription and its newest message.
pub struct Latest<M: RosMessage + Stamped> {
    sub: Subscriber<M>,
    value: Option<(M, Instant)>,
}

impl<M: RosMessage + Stamped> Latest<M> {
    pub fn new(sub: Subscriber<M>) -> Latest<M> {
        Latest { sub, value: None }
    }

    /// Keeps `m` unless a newer message is already held.
    fn offer(&mut self, m: M) {
        let now = Instant::now();
        let held = self.value.as_ref().map(|(h, at)| (h.stamp(), *at));
        if supersedes(held, m.stamp(), now) {
            self.value = Some((m, now));
        }
    }

    pub fn topic(&self) -> &str {
        self.sub.topic()
    }

    /// The newest message received, however old.
    pub fn newest(&self) -> Option<&M> {
        self.value.as_ref().map(|(m, _)| m)
    }

    /// Takes every waiting message; undecodable ones are returned as errors to warn
    /// about (the newest good one is kept).
    pub fn drain(&mut self) -> Vec<RuntimeError> {
        let mut errors = Vec::new();
        loop {
            match self.sub.try_recv() {
                Ok(Some(m)) => self.offer(m),
                Ok(None) => return errors,
                Err(e) => errors.push(e),
            }
        }
    }

    /// Waits up to `wait` for a message stamped at or after `stamp` (returns at once
    /// when the newest one already is); errors are returned as by [`Self::drain`].
    pub async fn reach(&mut self, stamp: Time, wait: Duration) -> Vec<RuntimeError> {
        let target = stamp.to_nanos();
        let mut errors = self.drain();
        let deadline = Instant::now() + wait;
        while self
            .value
            .as_ref()
            .is_none_or(|(m, _)| m.stamp().to_nanos() < target)
        {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            match self.sub.recv_timeout(left).await {
                Ok(Some(m)) => self.offer(m),
                Ok(None) => break,
                Err(e) => errors.push(e),
            }
        }
        errors
    }

    /// The newest message if it arrived within `timeout`.
    pub fn fresh(&self, timeout: Duration) -> Option<&M> {
        self.value
            .as_ref()
            .filter(|(_, at)| at.elapsed() <= timeout)
            .map(|(m, _)| m)
    }

    /// The newest message if it is stamped at or after `stamp` (it belongs to that
    /// step, however long ago it arrived: lockstep runs wait as long as they need) or
    /// arrived within `timeout`.
    pub fn fresh_for(&self, stamp: Time, timeout: Duration) -> Option<&M> {
        let target = stamp.to_nanos();
        self.value
            .as_ref()
            .filter(|(m, at)| m.stamp().to_nanos() >= target || at.elapsed() <= timeout)
            .map(|(m, _)| m)
    }

    /// Why the input is not fresh, for a watchdog's warning.
    pub fn why_stale(&self) -> String {
        match &self.value {
            None => format!("{}: nothing received yet", self.sub.topic()),
            Some((_, at)) => format!(
                "{}: last message {:.2} s ago",
                self.sub.topic(),
                at.elapsed().as_secs_f64()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
