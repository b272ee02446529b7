//! Episode events as a consumer of a step's observation applies them: an event is
//! about the state it is stamped with, so it takes effect for the observation of that
//! stamp (the simulator's step applies a waypoint reached before its observation) and
//! waits while the observations decided on are older. Events are kept in arrival
//! order; one simulator stamps them in order.

use auv_msgs::auv::EpisodeEvent;
use auv_msgs::builtin_interfaces::Time;
use std::collections::VecDeque;

/// Events received and not yet due.
#[derive(Debug, Clone, Default)]
pub struct EventQueue {
    pending: VecDeque<EpisodeEvent>,
}

impl EventQueue {
    pub fn new() -> EventQueue {
        EventQueue::default()
    }

    /// An event arrived. A RESET drops the events stamped after it (of a simulator
    /// that restarted with earlier stamps); those stamped before it stay due, for an
    /// observation of the episode it ends may still be on its way (a busy consumer
    /// reads the next episode's RESET before the last observation of this one).
    pub fn push(&mut self, e: EpisodeEvent) {
        if e.kind == EpisodeEvent::RESET {
            let at = e.header.stamp.to_nanos();
            self.pending.retain(|p| p.header.stamp.to_nanos() <= at);
        }
        self.pending.push_back(e);
    }

    /// Takes the events due for the observation stamped `stamp` (stamped at or before
    /// it), in order; later ones stay. Of due events before a due RESET only the RESET
    /// and what follows it are returned: the others were of an episode that is over
    /// and whose observation never came.
    pub fn take_due(&mut self, stamp: Time) -> Vec<EpisodeEvent> {
        let due = self
            .pending
            .iter()
            .take_while(|e| e.header.stamp.to_nanos() <= stamp.to_nanos())
            .count();
        let mut events: Vec<EpisodeEvent> = self.pending.drain(..due).collect();
        if let Some(reset) = events.iter().rposition(|e| e.kind == EpisodeEvent::RESET) {
            events.drain(..reset);
        }
        events
    }

    /// Whether a RESET is due for the observation stamped `stamp` (a consumer that
    /// reads its other inputs before taking the events starts the episode afresh).
    pub fn resets_by(&self, stamp: Time) -> bool {
        (self.pending.iter())
            .take_while(|e| e.header.stamp.to_nanos() <= stamp.to_nanos())
            .any(|e| e.kind == EpisodeEvent::RESET)
    }

    /// Events waiting for a later observation.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use auv_msgs::std_msgs::Header;

    fn event(ms: i64, kind: u8, waypoint: u32) -> EpisodeEvent {
        EpisodeEvent {
            header: Header::new(Time::from_nanos(ms * 1_000_000), "world"),
            kind,
            waypoint_index: waypoint,
            ..EpisodeEvent::default()
        }
    }

    #[test]
    fn an_event_is_due_from_the_observation_of_its_stamp_on() {
        let mut q = EventQueue::new();
        q.push(event(100, EpisodeEvent::RESET, 0));
        q.push(event(300, EpisodeEvent::WAYPOINT_REACHED, 0));
        let ms = |m: i64| Time::from_nanos(m * 1_000_000);
        assert_eq!(q.take_due(ms(99)).len(), 0, "stamped after the observation");
        let at = q.take_due(ms(100));
        assert_eq!(at.len(), 1, "stamped at the observation");
        assert_eq!(at[0].kind, EpisodeEvent::RESET);
        assert_eq!(q.len(), 1);
        let before = q.take_due(ms(400));
        assert_eq!(before.len(), 1, "stamped before the observation");
        assert!(q.is_empty());
    }

    #[test]
    fn a_reset_drops_the_events_stamped_after_it() {
        let mut q = EventQueue::new();
        q.push(event(900, EpisodeEvent::WAYPOINT_REACHED, 2));
        q.push(event(5, EpisodeEvent::RESET, 0));
        let due = q.take_due(Time::from_nanos(10_000_000));
        assert_eq!(due.len(), 1);
        assert_eq!(due[0].kind, EpisodeEvent::RESET);
    }

    /// The race CI met in replay: the next episode's RESET was read before the last
    /// scan of the episode it ends, and dropped that scan's arrival.
    #[test]
    fn the_last_observation_of_an_episode_gets_its_events_after_the_next_reset_arrived() {
        let mut q = EventQueue::new();
        q.push(event(300, EpisodeEvent::WAYPOINT_REACHED, 2));
        q.push(event(300, EpisodeEvent::DONE, 2));
        q.push(event(400, EpisodeEvent::RESET, 0));
        let ms = |m: i64| Time::from_nanos(m * 1_000_000);
        let kinds = |v: Vec<EpisodeEvent>| v.iter().map(|e| e.kind).collect::<Vec<_>>();
        assert!(q.resets_by(ms(400)) && !q.resets_by(ms(300)));
        let last = kinds(q.take_due(ms(300)));
        assert_eq!(last, [EpisodeEvent::WAYPOINT_REACHED, EpisodeEvent::DONE]);
        assert_eq!(kinds(q.take_due(ms(400))), [EpisodeEvent::RESET]);
    }

    /// When that observation never comes, the old episode's events do not leak into
    /// the new one.
    #[test]
    fn events_before_a_due_reset_are_moot() {
        let mut q = EventQueue::new();
        q.push(event(300, EpisodeEvent::WAYPOINT_REACHED, 2));
        q.push(event(400, EpisodeEvent::RESET, 0));
        q.push(event(400, EpisodeEvent::WAYPOINT_REACHED, 0));
        let due = q.take_due(Time::from_nanos(500_000_000));
        let kinds: Vec<u8> = due.iter().map(|e| e.kind).collect();
        assert_eq!(kinds, [EpisodeEvent::RESET, EpisodeEvent::WAYPOINT_REACHED]);
    }
}
