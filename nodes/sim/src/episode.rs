//! Episode bookkeeping: the events of the paper's tasks (reset, waypoint reached,
//! collision, timeout, done) checked once per control step.

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    Reset,
    WaypointReached,
    Collision,
    /// The time limit: a truncation, not a terminal state of the task.
    Timeout,
    /// Every waypoint reached, or the end of the pipeline passed.
    Done,
    /// The camera lost the pipe (the reward extraction decides it, not the simulator).
    PipelineLost,
}

/// One event, stamped with the sim time it happened at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Event {
    pub kind: EventKind,
    pub time_ns: u64,
    /// For WAYPOINT_REACHED the waypoint just reached; otherwise the current target.
    pub waypoint_index: u32,
    pub episode_id: u32,
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Collision,
    Timeout,
    Done,
    /// The camera lost the pipe (the reward's PIPELINE_LOST): decided outside the
    /// simulator, by whoever extracts the centre line.
    PipelineLost,
}

impl Ending {
    pub fn kind(self) -> EventKind {
        match self {
            Ending::Collision => EventKind::Collision,
            Ending::Timeout => EventKind::Timeout,
            Ending::Done => EventKind::Done,
            Ending::PipelineLost => EventKind::PipelineLost,
        }
    }
}

/// The episode in progress.
#[derive(Debug, Clone)]
pub struct Episode {
    pub id: u32,
    pub seed: u64,
    pub start_ns: u64,
    /// Index of the waypoint to reach next.
    pub target: usize,
    pub ended: Option<Ending>,
}

impl Episode {
    pub fn event(&self, kind: EventKind, time_ns: u64) -> Event {
        Event {
            kind,
            time_ns,
            waypoint_index: self.target as u32,
            episode_id: self.id,
        }
    }
}
