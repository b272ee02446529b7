//! A sensor that flags its invalid samples (a DVL ping without bottom lock) is read
//! through its last valid sample for a bounded time, then said to be lost: what a
//! dead-reckoning consumer may assume of a vehicle that keeps its speed for a few
//! pings, and no longer. Time is the samples' stamps, so a replay holds exactly as
//! the live run did.

/// How a flagged sample is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Held<T> {
    /// The sample was valid.
    Valid(T),
    /// The sample was invalid: the last valid one, `age_ns` older.
    Held { value: T, age_ns: u64 },
    /// Invalid for longer than the hold (or nothing valid since the reset): since
    /// the last valid sample's stamp, if there was one.
    Lost { since_ns: Option<u64> },
}

impl<T: Copy> Held<T> {
    /// The value to use, unless lost.
    pub fn value(&self) -> Option<T> {
        match *self {
            Held::Valid(v) | Held::Held { value: v, .. } => Some(v),
            Held::Lost { .. } => None,
        }
    }
}

/// The last valid sample of one input and how long it may stand in.
#[derive(Debug, Clone)]
pub struct LastValid<T> {
    hold_ns: u64,
    last: Option<(u64, T)>,
}

impl<T: Copy> LastValid<T> {
    /// Holds a valid sample for up to `hold_ns` after its stamp.
    pub fn new(hold_ns: u64) -> LastValid<T> {
        LastValid {
            hold_ns,
            last: None,
        }
    }

    /// Forgets the last valid sample (a new episode: the vehicle was placed anew).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The sample stamped `stamp_ns`, `Some` when valid; a stamp before the held one
    /// is a restarted clock and forgets it.
    pub fn update(&mut self, stamp_ns: u64, sample: Option<T>) -> Held<T> {
        if self.last.is_some_and(|(at, _)| stamp_ns < at) {
            self.last = None;
        }
        if let Some(v) = sample {
            self.last = Some((stamp_ns, v));
            return Held::Valid(v);
        }
        match self.last {
            Some((at, value)) if stamp_ns - at <= self.hold_ns => Held::Held {
                value,
                age_ns: stamp_ns - at,
            },
            Some((at, _)) => Held::Lost { since_ns: Some(at) },
            None => Held::Lost { since_ns: None },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn an_invalid_sample_reads_the_last_valid_one_until_the_hold_runs_out() {
        let mut h = LastValid::new(300 * MS);
        assert_eq!(h.update(0, Some(1.0)), Held::Valid(1.0));
        assert_eq!(
            h.update(100 * MS, None),
            Held::Held {
                value: 1.0,
                age_ns: 100 * MS
            }
        );
        assert_eq!(h.update(300 * MS, None).value(), Some(1.0), "at the bound");
        assert_eq!(h.update(400 * MS, None), Held::Lost { since_ns: Some(0) });
        assert_eq!(h.update(500 * MS, Some(2.0)), Held::Valid(2.0), "recovers");
    }

    #[test]
    fn a_reset_or_a_restarted_clock_holds_nothing_over() {
        let mut h = LastValid::new(300 * MS);
        h.update(1000 * MS, Some(1.0));
        h.reset();
        assert_eq!(h.update(1100 * MS, None), Held::Lost { since_ns: None });
        h.update(1200 * MS, Some(1.0));
        assert_eq!(h.update(100 * MS, None), Held::Lost { since_ns: None });
    }
}
