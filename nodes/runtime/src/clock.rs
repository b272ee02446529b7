//! Node time: wall time, or simulated time from /clock (rosgraph_msgs/Clock) when
//! `use_sim_time` is true. ros2-client keeps a sim time too (vendor/ros2-client fixes
//! its /clock type), but nothing can wait on it: this clock wakes its waiters when
//! /clock moves, so sim-time sleeps pause with a paused simulation.

use auv_msgs::builtin_interfaces::Time;
use event_listener::Event;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};

/// Current time of a node; clones share it.
#[derive(Clone)]
pub struct NodeClock {
    inner: Arc<ClockState>,
}

struct ClockState {
    sim: bool,
    /// Latest /clock value [ns]; 0 until the first one arrives.
    sim_nanos: AtomicI64,
    received: AtomicBool,
    advanced: Event,
}

impl NodeClock {
    /// Wall time (`sim == false`) or sim time, which starts at 0.
    pub fn new(sim: bool) -> NodeClock {
        NodeClock {
            inner: Arc::new(ClockState {
                sim,
                sim_nanos: AtomicI64::new(0),
                received: AtomicBool::new(false),
                advanced: Event::new(),
            }),
        }
    }

    pub fn is_sim(&self) -> bool {
        self.inner.sim
    }

    /// Whether sim time has been received at least once (always true for wall time).
    pub fn is_running(&self) -> bool {
        !self.inner.sim || self.inner.received.load(Ordering::SeqCst)
    }

    /// Records a /clock sample as the current time. An earlier time is taken as is:
    /// a simulator restart or a looping bag legitimately sends one.
    pub fn set_sim_time(&self, t: Time) {
        self.inner.sim_nanos.store(t.to_nanos(), Ordering::SeqCst);
        self.inner.received.store(true, Ordering::SeqCst);
        self.inner.advanced.notify(usize::MAX);
    }

    /// Now, as a ROS time stamp.
    pub fn now(&self) -> Time {
        Time::from_nanos(self.now_nanos())
    }

    /// Now in nanoseconds (since the epoch, or since sim start).
    pub fn now_nanos(&self) -> i64 {
        if self.inner.sim {
            self.inner.sim_nanos.load(Ordering::SeqCst)
        } else {
            wall_nanos()
        }
    }

    /// Waits until the clock reads at least `deadline_nanos`: a wall timer for wall
    /// time, /clock updates for sim time (a paused simulation pauses the wait).
    pub async fn sleep_until(&self, deadline_nanos: i64) {
        if !self.inner.sim {
            let wait = deadline_nanos - self.now_nanos();
            if wait > 0 {
                smol::Timer::after(std::time::Duration::from_nanos(wait as u64)).await;
            }
            return;
        }
        loop {
            let listener = self.inner.advanced.listen();
            if self.now_nanos() >= deadline_nanos {
                return;
            }
            listener.await;
        }
    }
}

/// Wall-clock nanoseconds since the Unix epoch (0 if the system clock is before it).
pub fn wall_nanos() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_time_follows_clock_samples() {
        let c = NodeClock::new(true);
        assert!(!c.is_running());
        assert_eq!(c.now_nanos(), 0);
        let d = c.clone();
        let h = std::thread::spawn(move || {
            for ms in 1..=5 {
                std::thread::sleep(std::time::Duration::from_millis(2));
                d.set_sim_time(Time::from_nanos(ms * 100_000_000));
            }
        });
        smol::block_on(c.sleep_until(300_000_000));
        assert!(c.now_nanos() >= 300_000_000);
        h.join().unwrap();
        assert_eq!(
            c.now(),
            Time {
                sec: 0,
                nanosec: 500_000_000
            }
        );
    }

    #[test]
    fn wall_time_is_epoch_based() {
        let c = NodeClock::new(false);
        assert!(c.is_running());
        assert!(c.now().sec > 1_600_000_000);
    }
}
