//! Test-only delay and reordering of received messages. DDS over loopback neither
//! delays nor reorders, and `tc netem` is not in this machine's kernel, so tests ask
//! for it here: with `AUV_TEST_RECV_DELAY=MIN-MAX[:TOPIC,...]` (milliseconds) every
//! message a subscription of the process takes (of the listed topics, matched by
//! suffix; all when none are listed) is held back a uniform random MIN..=MAX ms
//! before the node sees it, and released in order of release time, so a message held
//! longer is overtaken by the next one. The random sequence is seeded by the topic
//! name: a rerun delays the same messages alike. Unset: no hold queue at all.

use std::time::{Duration, Instant};

pub const ENV: &str = "AUV_TEST_RECV_DELAY";

/// The parsed variable.
#[derive(Debug, Clone, PartialEq)]
pub struct DelaySpec {
    pub min: Duration,
    pub max: Duration,
    /// Topic suffixes it applies to; empty: every topic.
    pub topics: Vec<String>,
}

impl DelaySpec {
    /// The variable's value, if set.
    pub fn from_env() -> Result<Option<DelaySpec>, String> {
        match std::env::var(ENV) {
            Ok(text) => DelaySpec::parse(&text).map(Some),
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(e) => Err(format!("{ENV}: {e}")),
        }
    }

    pub fn parse(text: &str) -> Result<DelaySpec, String> {
        let bad = || {
            format!(
                "{ENV}={text:?}: expected MIN-MAX[:TOPIC,...] in ms, e.g. 0-80:sonar/scan,dvl/twist"
            )
        };
        let (range, topics) = text.split_once(':').unwrap_or((text, ""));
        let (min, max) = range.split_once('-').ok_or_else(bad)?;
        let ms = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
        let (min, max) = (ms(min)?, ms(max)?);
        if min > max || max > 60_000 {
            return Err(format!(
                "{}: MIN must be at most MAX, MAX at most 60000 ms",
                bad()
            ));
        }
        Ok(DelaySpec {
            min: Duration::from_millis(min),
            max: Duration::from_millis(max),
            topics: topics
                .split(',')
                .map(str::trim)
                .filter(|t| !t.is_empty())
                .map(str::to_owned)
                .collect(),
        })
    }

    pub fn applies_to(&self, topic: &str) -> bool {
        self.topics.is_empty() || self.topics.iter().any(|t| topic.ends_with(t.as_str()))
    }
}

/// Messages held back, each with its release time.
pub(crate) struct HoldQueue<T> {
    spec: DelaySpec,
    /// splitmix64 state.
    state: u64,
    /// (release, arrival order, item); unsorted, small.
    held: Vec<(Instant, u64, T)>,
    arrivals: u64,
}

impl<T> HoldQueue<T> {
    pub(crate) fn new(spec: DelaySpec, topic: &str) -> HoldQueue<T> {
        // FNV-1a of the topic name.
        let seed = topic.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        });
        HoldQueue {
            spec,
            state: seed,
            held: Vec::new(),
            arrivals: 0,
        }
    }

    fn next_random(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Holds `item`, received at `now`.
    pub(crate) fn hold(&mut self, item: T, now: Instant) {
        let span = (self.spec.max - self.spec.min).as_micros() as u64;
        let delay = self.spec.min + Duration::from_micros(self.next_random() % (span + 1));
        self.held.push((now + delay, self.arrivals, item));
        self.arrivals += 1;
    }

    /// The earliest release time, if anything is held.
    pub(crate) fn next_release(&self) -> Option<Instant> {
        self.held.iter().map(|(at, _, _)| *at).min()
    }

    /// The held item released first, if its time has come at `now`.
    pub(crate) fn release(&mut self, now: Instant) -> Option<T> {
        let k = (0..self.held.len())
            .filter(|&k| self.held[k].0 <= now)
            .min_by_key(|&k| (self.held[k].0, self.held[k].1))?;
        Some(self.held.swap_remove(k).2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_parses_or_says_what_it_expects() {
        let s = DelaySpec::parse("5-80:sonar/scan, dvl/twist").unwrap();
        assert_eq!(s.min, Duration::from_millis(5));
        assert_eq!(s.max, Duration::from_millis(80));
        assert!(s.applies_to("/girona500/sonar/scan"));
        assert!(s.applies_to("/girona500/dvl/twist"));
        assert!(!s.applies_to("/girona500/imu/data"));
        assert!(DelaySpec::parse("0-0").unwrap().applies_to("/any"));
        for bad in ["", "80", "80-5", "a-b", "0-70000"] {
            let e = DelaySpec::parse(bad).unwrap_err();
            assert!(e.contains(ENV) && e.contains("MIN-MAX"), "{bad}: {e}");
        }
    }

    /// Releases everything `q` holds, in order, each at its release time.
    fn drain(q: &mut HoldQueue<u32>) -> Vec<(Instant, u32)> {
        let mut out = Vec::new();
        while let Some(next) = q.next_release() {
            assert!(
                q.release(next - Duration::from_micros(1)).is_none(),
                "early"
            );
            out.push((next, q.release(next).unwrap()));
        }
        out
    }

    #[test]
    fn held_messages_are_released_in_release_order_and_overtake() {
        let t0 = Instant::now();
        let arrival = |k: u32| t0 + Duration::from_millis(10 * k as u64);
        let filled = || {
            let mut q = HoldQueue::new(DelaySpec::parse("0-100").unwrap(), "/t");
            // Ten messages 10 ms apart, each held 0..=100 ms.
            for k in 0..10 {
                q.hold(k, arrival(k));
            }
            q
        };
        let released = drain(&mut filled());
        for (at, k) in &released {
            let held = *at - arrival(*k);
            assert!(held <= Duration::from_millis(100), "{k} held {held:?}");
        }
        let order: Vec<u32> = released.iter().map(|(_, k)| *k).collect();
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(
            sorted,
            (0..10).collect::<Vec<_>>(),
            "nothing lost or duplicated"
        );
        assert_ne!(order, sorted, "some message overtook another");
        assert_eq!(drain(&mut filled()), released, "same topic, same delays");
    }
}
