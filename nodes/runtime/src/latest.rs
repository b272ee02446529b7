//! A subscription and its newest messages by stamp ([`auv_timing::Recent`]), with the
//! waiting a DDS node does for the input of a step's stamp.

use crate::{RuntimeError, Subscriber};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::{RosMessage, Stamped};
use auv_timing::Recent;
use std::time::{Duration, Instant};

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
        let mut errors = self.drain();
        let deadline = Instant::now() + wait;
        while !self.recent.reached(stamp) {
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
        self.recent.fresh(timeout, Instant::now())
    }

    /// The newest message if it is stamped at or after `stamp` or arrived within
    /// `timeout` ([`Recent::fresh_for`]).
    pub fn fresh_for(&self, stamp: Time, timeout: Duration) -> Option<&M> {
        self.recent.fresh_for(stamp, timeout, Instant::now())
    }

    /// Why the input is not fresh, for a watchdog's warning.
    pub fn why_stale(&self) -> String {
        self.recent.why_stale(self.sub.topic(), Instant::now())
    }
}
