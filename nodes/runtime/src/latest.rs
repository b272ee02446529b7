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
use std::collections::VecDeque;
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

/// The newest messages of a topic by stamp, oldest first, and when the newest came.
struct Recent<M> {
    messages: VecDeque<M>,
    keep: usize,
    arrived: Option<Instant>,
}

impl<M: Stamped> Recent<M> {
    fn new(keep: usize) -> Recent<M> {
        let keep = keep.max(1);
        Recent {
            messages: VecDeque::with_capacity(keep),
            keep,
            arrived: None,
        }
    }

    /// Keeps `m` unless a newer message is already held; a restarted clock forgets
    /// the messages of the old one.
    fn offer(&mut self, m: M, now: Instant) {
        let held = self
            .messages
            .back()
            .zip(self.arrived)
            .map(|(h, at)| (h.stamp(), at));
        if !supersedes(held, m.stamp(), now) {
            return;
        }
        if held.is_some_and(|(stamp, _)| m.stamp() < stamp) {
            self.messages.clear();
        }
        if self.messages.len() == self.keep {
            self.messages.pop_front();
        }
        self.messages.push_back(m);
        self.arrived = Some(now);
    }

    fn newest(&self) -> Option<&M> {
        self.messages.back()
    }

    fn closest(&self, stamp: Time, tolerance: Duration) -> Option<&M> {
        let target = stamp.to_nanos();
        let dt = |m: &M| (m.stamp().to_nanos() - target).unsigned_abs();
        self.messages
            .iter()
            .min_by_key(|m| dt(m))
            .filter(|m| dt(m) <= tolerance.as_nanos() as u64)
    }
}

/// A subscription, its newest message, and the few before it (for a consumer that
/// may fall behind, such as the reward node, whose sensor queue can lag the state).
pub struct Latest<M: RosMessage + Stamped> {
    sub: Subscriber<M>,
    recent: Recent<M>,
}

impl<M: RosMessage + Stamped> Latest<M> {
    /// Holds only the newest message.
    pub fn new(sub: Subscriber<M>) -> Latest<M> {
        Latest::with_history(sub, 1)
    }

    /// Holds the newest `keep` messages (at least 1), for [`Self::closest`].
    pub fn with_history(sub: Subscriber<M>, keep: usize) -> Latest<M> {
        Latest {
            sub,
            recent: Recent::new(keep),
        }
    }

    fn offer(&mut self, m: M) {
        self.recent.offer(m, Instant::now());
    }

    pub fn topic(&self) -> &str {
        self.sub.topic()
    }

    /// The newest message received, however old.
    pub fn newest(&self) -> Option<&M> {
        self.recent.newest()
    }

    /// The held message stamped closest to `stamp` (the earlier of two equally
    /// close), within `tolerance`.
    pub fn closest(&self, stamp: Time, tolerance: Duration) -> Option<&M> {
        self.recent.closest(stamp, tolerance)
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
        while self.newest().is_none_or(|m| m.stamp().to_nanos() < target) {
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

    /// As [`Self::reach`], but only once the topic has been heard from: a publisher
    /// that never sends (an optional input) costs no wait.
    pub async fn reach_if_heard(&mut self, stamp: Time, wait: Duration) -> Vec<RuntimeError> {
        let mut errors = self.drain();
        if self.newest().is_some() {
            errors.extend(self.reach(stamp, wait).await);
        }
        errors
    }

    /// The newest message if it arrived within `timeout`.
    pub fn fresh(&self, timeout: Duration) -> Option<&M> {
        self.newest().filter(|_| {
            self.recent
                .arrived
                .is_some_and(|at| at.elapsed() <= timeout)
        })
    }

    /// The newest message if it is stamped at or after `stamp` (it belongs to that
    /// step, however long ago it arrived: lockstep runs wait as long as they need) or
    /// arrived within `timeout`.
    pub fn fresh_for(&self, stamp: Time, timeout: Duration) -> Option<&M> {
        let target = stamp.to_nanos();
        let recent = self
            .recent
            .arrived
            .is_some_and(|at| at.elapsed() <= timeout);
        self.newest()
            .filter(|m| m.stamp().to_nanos() >= target || recent)
    }

    /// Why the input is not fresh, for a watchdog's warning.
    pub fn why_stale(&self) -> String {
        match self.recent.arrived {
            None => format!("{}: nothing received yet", self.sub.topic()),
            Some(at) => format!(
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

    struct At(Time);

    impl Stamped for At {
        fn stamp(&self) -> Time {
            self.0
        }
    }

    #[test]
    fn a_consumer_behind_the_state_finds_the_message_of_its_stamp() {
        let t = Instant::now();
        let ms = |m: i64| Time::from_nanos(m * 1_000_000);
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
}
