//! Rate limit for a warning that repeats with every message (a bad image at 30 Hz):
//! the first occurrence is reported at once, then at most once per period with the
//! number held back, and the end of a run of them can be reported as a recovery.

use std::time::{Duration, Instant};

#[derive(Debug, Clone)]
pub struct Throttle {
    period: Duration,
    last: Option<Instant>,
    held: u64,
    active: bool,
}

impl Throttle {
    pub fn new(period: Duration) -> Throttle {
        Throttle {
            period,
            last: None,
            held: 0,
            active: false,
        }
    }

    /// Records one occurrence; `Some(n)` when it should be reported now, n being the
    /// occurrences held back since the last report.
    pub fn hit(&mut self) -> Option<u64> {
        self.hit_at(Instant::now())
    }

    /// As [`Self::hit`], at `now` (a core with time injected).
    pub fn hit_at(&mut self, now: Instant) -> Option<u64> {
        self.active = true;
        if self
            .last
            .is_some_and(|t| now.duration_since(t) < self.period)
        {
            self.held += 1;
            return None;
        }
        self.last = Some(now);
        Some(std::mem::take(&mut self.held))
    }

    /// Ends a run of occurrences: true when there was one (so "recovered" is said
    /// once); the next occurrence is reported at once.
    pub fn clear(&mut self) -> bool {
        let was = self.active;
        self.active = false;
        self.last = None;
        self.held = 0;
        was
    }
}

/// " (N more held back)" for a report, empty for none.
pub fn held_back(n: u64) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(" ({n} more since the last report)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_at_once_then_once_per_period() {
        let mut t = Throttle::new(Duration::from_secs(1));
        let t0 = Instant::now();
        assert_eq!(t.hit_at(t0), Some(0));
        assert_eq!(t.hit_at(t0 + Duration::from_millis(300)), None);
        assert_eq!(t.hit_at(t0 + Duration::from_millis(600)), None);
        assert_eq!(t.hit_at(t0 + Duration::from_millis(1100)), Some(2));
        assert!(t.clear());
        assert!(!t.clear());
        assert_eq!(t.hit_at(t0 + Duration::from_millis(1200)), Some(0));
        assert_eq!(held_back(0), "");
        assert_eq!(held_back(3), " (3 more since the last report)");
    }
}
