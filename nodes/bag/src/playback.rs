//! Playback timing, as `ros2 bag play` keeps it: bag time as a function of wall time,
//! the rate and the pauses, and for each message of the bag what is due before it is
//! published (a wait, a /clock tick). Time is injected, so bag_play is a shell that
//! sleeps and publishes what this says and the rules are tested without DDS.

use std::time::{Duration, Instant};

/// Shortest and longest sleep between checks while a message is not yet due: short
/// enough to publish /clock and serve pause requests on time, long enough not to spin.
const MIN_WAIT: Duration = Duration::from_micros(100);
const MAX_WAIT: Duration = Duration::from_millis(5);

/// Bag time against wall time.
#[derive(Debug, Clone)]
pub struct Timeline {
    rate: f64,
    bag_start_ns: u64,
    wall_start: Instant,
    paused_since: Option<Instant>,
    paused_total: Duration,
}

impl Timeline {
    /// Bag time `bag_start_ns` at wall time `now`, advancing `rate` times as fast.
    pub fn new(rate: f64, bag_start_ns: u64, now: Instant) -> Timeline {
        Timeline {
            rate,
            bag_start_ns,
            wall_start: now,
            paused_since: None,
            paused_total: Duration::ZERO,
        }
    }

    /// Bag time at `now`, ns (held while paused).
    pub fn bag_now_ns(&self, now: Instant) -> u64 {
        let now = self.paused_since.unwrap_or(now);
        let played = now
            .saturating_duration_since(self.wall_start)
            .saturating_sub(self.paused_total);
        self.bag_start_ns + (played.as_secs_f64() * self.rate * 1e9) as u64
    }

    pub fn is_paused(&self) -> bool {
        self.paused_since.is_some()
    }

    /// Pauses or resumes at `now`; false when it already was so.
    pub fn set_paused(&mut self, paused: bool, now: Instant) -> bool {
        match (paused, self.paused_since) {
            (true, None) => self.paused_since = Some(now),
            (false, Some(since)) => {
                self.paused_total += now.saturating_duration_since(since);
                self.paused_since = None;
            }
            _ => return false,
        }
        true
    }
}

/// What to do before the next message of the bag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Publish /clock at this bag time, ns, then ask again.
    Clock(u64),
    /// Sleep this long, then ask again.
    Wait(Duration),
    /// Publish the message.
    Publish,
}

/// A timeline with its /clock schedule.
#[derive(Debug, Clone)]
pub struct Playback {
    pub timeline: Timeline,
    /// Wall time between /clock messages; `None`: no /clock.
    clock_period: Option<Duration>,
    last_clock: Option<Instant>,
}

impl Playback {
    pub fn new(timeline: Timeline, clock_period: Option<Duration>) -> Playback {
        Playback {
            timeline,
            clock_period,
            last_clock: None,
        }
    }

    /// What is due at `now` before the message logged at `log_ns`: /clock first when
    /// its period is up (never past the message's time, never while paused), then the
    /// message once bag time has reached it, else a wait.
    pub fn next(&mut self, log_ns: u64, now: Instant) -> Step {
        let bag_ns = self.timeline.bag_now_ns(now);
        if let Some(period) = self.clock_period
            && !self.timeline.is_paused()
            && self
                .last_clock
                .is_none_or(|t| now.saturating_duration_since(t) >= period)
        {
            self.last_clock = Some(now);
            return Step::Clock(bag_ns.min(log_ns));
        }
        if !self.timeline.is_paused() && bag_ns >= log_ns {
            return Step::Publish;
        }
        let wall = (log_ns.saturating_sub(bag_ns) as f64 / self.timeline.rate) as u64;
        Step::Wait(Duration::from_nanos(wall).clamp(MIN_WAIT, MAX_WAIT))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn bag_time_runs_at_the_rate_and_stands_while_paused() {
        let t0 = Instant::now();
        let mut t = Timeline::new(2.0, 1_000, t0);
        assert_eq!(t.bag_now_ns(t0 + 10 * MS), 1_000 + 20_000_000);
        assert!(t.set_paused(true, t0 + 10 * MS));
        assert!(!t.set_paused(true, t0 + 11 * MS), "already paused");
        assert_eq!(t.bag_now_ns(t0 + 500 * MS), 1_000 + 20_000_000);
        assert!(t.set_paused(false, t0 + 510 * MS));
        assert_eq!(t.bag_now_ns(t0 + 520 * MS), 1_000 + 40_000_000);
    }

    #[test]
    fn a_message_waits_for_its_time_with_clock_ticks_before_it() {
        let t0 = Instant::now();
        let mut p = Playback::new(Timeline::new(1.0, 0, t0), Some(100 * MS));
        let log_ns = 250_000_000;
        let us = Duration::from_micros(1);
        assert_eq!(
            p.next(log_ns, t0),
            Step::Clock(0),
            "the first /clock at once"
        );
        assert_eq!(
            p.next(log_ns, t0),
            Step::Wait(5 * MS),
            "waits in short sleeps"
        );
        assert_eq!(p.next(log_ns, t0 + 100 * MS), Step::Clock(100_000_000));
        assert_eq!(p.next(log_ns, t0 + 100 * MS), Step::Wait(5 * MS));
        assert_eq!(p.next(log_ns, t0 + 249_950 * us), Step::Clock(249_950_000));
        assert_eq!(
            p.next(log_ns, t0 + 249_950 * us),
            Step::Wait(MIN_WAIT),
            "50 us to go: the shortest sleep"
        );
        assert_eq!(p.next(log_ns, t0 + 249_980 * us), Step::Wait(MIN_WAIT));
        assert_eq!(p.next(log_ns, t0 + 250 * MS), Step::Publish);
        // Behind schedule: /clock never runs past the message.
        assert_eq!(p.next(log_ns, t0 + 400 * MS), Step::Clock(log_ns));
        assert_eq!(p.next(log_ns, t0 + 400 * MS), Step::Publish);
    }

    #[test]
    fn nothing_is_published_while_paused() {
        let t0 = Instant::now();
        let mut p = Playback::new(Timeline::new(1.0, 0, t0), None);
        p.timeline.set_paused(true, t0);
        assert_eq!(p.next(0, t0 + 1000 * MS), Step::Wait(MIN_WAIT));
        p.timeline.set_paused(false, t0 + 1000 * MS);
        assert_eq!(p.next(0, t0 + 1000 * MS), Step::Publish);
    }
}
