//! The live progress line the launch scripts show: sim time, episode, return so far,
//! waypoints reached and collisions, and in pipeline mode the centre line's heading
//! error and how often the pipe is in view; a line every `progress_period_s` of wall
//! time (0: never), with time injected.

use auv_msgs::auv::EpisodeEvent;
use auv_msgs::builtin_interfaces::Time;
use std::time::{Duration, Instant};

pub struct Progress {
    period: Option<Duration>,
    last: Instant,
    episode: u32,
    sim_s: f64,
    return_: f64,
    waypoints: u32,
    collisions: u32,
    /// Frames of the episode, frames with the pipe in view, sum of |heading| of
    /// those, rad.
    frames: u64,
    in_view: u64,
    abs_heading_sum: f64,
}

impl Progress {
    /// Started at `now`; `period`: wall time between lines, `None` for none.
    pub fn new(period: Option<Duration>, now: Instant) -> Progress {
        Progress {
            period,
            last: now,
            episode: 0,
            sim_s: 0.0,
            return_: 0.0,
            waypoints: 0,
            collisions: 0,
            frames: 0,
            in_view: 0,
            abs_heading_sum: 0.0,
        }
    }

    /// Counts an episode event; a RESET starts the sums again.
    pub fn event(&mut self, e: &EpisodeEvent) {
        match e.kind {
            EpisodeEvent::RESET => {
                *self = Progress {
                    period: self.period,
                    last: self.last,
                    episode: e.episode_id,
                    ..Progress::new(None, self.last)
                }
            }
            EpisodeEvent::WAYPOINT_REACHED => self.waypoints += 1,
            EpisodeEvent::COLLISION => self.collisions += 1,
            _ => {}
        }
    }

    /// Counts one camera frame's centre line: `heading` rad when the pipe is seen.
    pub fn frame(&mut self, heading: Option<f64>) {
        self.frames += 1;
        if let Some(h) = heading {
            self.in_view += 1;
            self.abs_heading_sum += h.abs();
        }
    }

    /// Adds a published reward at `now`; the line when one is due.
    pub fn reward(&mut self, stamp: Time, total: f64, now: Instant) -> Option<String> {
        self.sim_s = stamp.as_secs_f64();
        self.return_ += total;
        let period = self.period?;
        if now.saturating_duration_since(self.last) < period {
            return None;
        }
        self.last = now;
        Some(format!("progress: {}", self.line()))
    }

    /// Waypoints and collisions for the obstacle task; for the pipeline task (frames
    /// seen) the heading error and the time the pipe was in view instead.
    fn line(&self) -> String {
        let mut s = format!(
            "sim {:.1} s, episode {}, return {:.1}",
            self.sim_s, self.episode, self.return_
        );
        if self.frames == 0 {
            s += &format!(
                ", {} waypoints, {} collisions",
                self.waypoints, self.collisions
            );
        } else {
            let seen = self.in_view.max(1) as f64;
            s += &format!(
                ", heading error {:.1} deg, pipe in view {:.0} %",
                (self.abs_heading_sum / seen).to_degrees(),
                100.0 * self.in_view as f64 / self.frames as f64
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_sums_one_episode() {
        let t0 = Instant::now();
        let mut p = Progress::new(Some(Duration::from_secs(1)), t0);
        let event = |kind, episode_id| EpisodeEvent {
            kind,
            episode_id,
            ..Default::default()
        };
        p.event(&event(EpisodeEvent::WAYPOINT_REACHED, 0));
        assert_eq!(p.reward(Time::from_nanos(1_000_000_000), 5.0, t0), None);
        p.event(&event(EpisodeEvent::RESET, 1));
        p.event(&event(EpisodeEvent::WAYPOINT_REACHED, 1));
        p.event(&event(EpisodeEvent::COLLISION, 1));
        assert_eq!(
            p.line(),
            "sim 0.0 s, episode 1, return 0.0, 1 waypoints, 1 collisions"
        );
        p.frame(Some(0.1));
        p.frame(Some(-0.3));
        p.frame(None);
        p.frame(None);
        p.reward(Time::from_nanos(2_500_000_000), -1.5, t0);
        let line = p.reward(
            Time::from_nanos(2_600_000_000),
            -1.0,
            t0 + Duration::from_secs(1),
        );
        assert_eq!(
            line.as_deref(),
            Some(
                "progress: sim 2.6 s, episode 1, return -2.5, heading error 11.5 deg, pipe in view 50 %"
            )
        );
    }
}
