//! The latest message of each secondary input with its wall-clock arrival, for the
//! watchdog: an input older than the timeout is stale.

use auv_msgs::RosMessage;
use auv_runtime::Subscriber;
use std::time::{Duration, Instant};

/// A subscription and its newest message.
pub struct Latest<M: RosMessage> {
    pub sub: Subscriber<M>,
    value: Option<(M, Instant)>,
}

impl<M: RosMessage> Latest<M> {
    pub fn new(sub: Subscriber<M>) -> Latest<M> {
        Latest { sub, value: None }
    }

    /// Takes every waiting message; undecodable ones are returned as errors to warn
    /// about (the newest good one is kept).
    pub fn drain(&mut self) -> Vec<String> {
        let mut errors = Vec::new();
        loop {
            match self.sub.try_recv() {
                Ok(Some(m)) => self.value = Some((m, Instant::now())),
                Ok(None) => return errors,
                Err(e) => errors.push(e.to_string()),
            }
        }
    }

    /// The newest message if it arrived within `timeout`.
    pub fn fresh(&self, timeout: Duration) -> Option<&M> {
        self.value
            .as_ref()
            .filter(|(_, at)| at.elapsed() <= timeout)
            .map(|(m, _)| m)
    }

    /// Why the input is not fresh, for the watchdog's warning.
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
