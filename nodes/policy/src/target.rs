//! The waypoint an obstacle episode's policy tracks, moved by the episode's events: a
//! RESET starts the episode at its waypoint, a WAYPOINT_REACHED moves on to the next
//! one (the last one stays tracked until the episode ends). One implementation for
//! the policy's runner (so policy_node's core and the evaluation), the trainer's
//! environments and the decisions rebuilt from bags.

use auv_msgs::auv::EpisodeEvent;

/// What an event changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Retarget {
    /// A RESET: a new episode, tracking its first waypoint.
    NewEpisode,
    /// A WAYPOINT_REACHED: the next waypoint (or the last one again).
    NextWaypoint,
}

/// The tracked waypoint of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    waypoint: usize,
    count: usize,
}

impl Target {
    /// Tracking waypoint 0 of `count`.
    pub fn new(count: usize) -> Target {
        Target { waypoint: 0, count }
    }

    /// The waypoint tracked (its one-hot code in the observation).
    pub fn waypoint(&self) -> usize {
        self.waypoint
    }

    /// Applies an event of kind `kind` (an `EpisodeEvent` kind) naming waypoint
    /// `index`; other kinds change nothing.
    pub fn apply(&mut self, kind: u8, index: u32) -> Option<Retarget> {
        let index = index as usize;
        match kind {
            EpisodeEvent::RESET => {
                self.waypoint = index;
                Some(Retarget::NewEpisode)
            }
            EpisodeEvent::WAYPOINT_REACHED => {
                self.waypoint = if index + 1 == self.count {
                    index
                } else {
                    index + 1
                };
                Some(Retarget::NextWaypoint)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_move_the_target_and_the_last_waypoint_stays() {
        let mut t = Target::new(3);
        assert_eq!(t.apply(EpisodeEvent::RESET, 1), Some(Retarget::NewEpisode));
        assert_eq!(t.waypoint(), 1);
        assert_eq!(
            t.apply(EpisodeEvent::WAYPOINT_REACHED, 1),
            Some(Retarget::NextWaypoint)
        );
        assert_eq!(t.waypoint(), 2);
        t.apply(EpisodeEvent::WAYPOINT_REACHED, 2);
        assert_eq!(t.waypoint(), 2, "the last one stays tracked");
        assert_eq!(t.apply(EpisodeEvent::COLLISION, 0), None);
        assert_eq!(t.waypoint(), 2);
        t.apply(EpisodeEvent::RESET, 0);
        assert_eq!(t.waypoint(), 0);
    }
}
