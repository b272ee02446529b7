//! The newest message of a secondary input, with its wall-clock arrival: a node
//! that decides on one topic (a scan, a frame) waits briefly for the other inputs of
//! that message's stamp, so lockstep runs use the state of the same step whatever
//! order DDS delivers the topics in, and a watchdog can tell a stale input.

use crate::{RuntimeError, Subscriber};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::{RosMessage, Stamped};
use std::time::{Duration, Instant};

/// A subscription and its newest message.
pub struct Latest<M: RosMessage + Stamped> {
    sub: Subscriber<M>,
    value: Option<(M, Instant)>,
}

impl<M: RosMessage + Stamped> Latest<M> {
    pub fn new(sub: Subscriber<M>) -> Latest<M> {
        Latest { sub, value: None }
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
                Ok(Some(m)) => self.value = Some((m, Instant::now())),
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
                Ok(Some(m)) => self.value = Some((m, Instant::now())),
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
