//! Recording the graph into a bag, as `ros2 bag record` does: which topics of the graph
//! to take (the listed ones, or every one of a type we know), a subscription matching
//! what each topic's publishers offer, each sample written with its log time and its
//! header stamp as publish time, losses counted per topic from the publishers'
//! sequence numbers; and the recorder's periodic duties (discovery, the stats line,
//! closing a chunk) with time injected. bag_record is the shell that receives.

use crate::ros::{self, GraphTopic, RawSubscriber};
use crate::{BagError, BagMetadata, BagWriter, ThreadedWriter, TopicId, TopicSpec, types};
use auv_runtime::{RosNode, RuntimeError, SampleInfo, SequenceGaps, Throttle, held_back};
use std::collections::BTreeSet;
use std::ops::Range;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// How often the graph is searched for topics to record.
pub const DISCOVERY_PERIOD: Duration = Duration::from_millis(500);

/// Why recording stopped.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// What to record.
#[derive(Debug, Clone)]
pub struct Selection {
    /// Fully qualified topic names.
    pub topics: Vec<String>,
    /// Every topic of a type auv_msgs knows.
    pub all: bool,
    /// History depth of each subscription; `None`: from what its publishers offer.
    pub depth: Option<usize>,
}

impl Selection {
    fn wants(&self, topic: &str) -> bool {
        self.all || self.topics.iter().any(|t| t == topic)
    }
}

/// One recorded topic.
struct Recorded {
    name: String,
    id: TopicId,
    has_header: bool,
    sub: Rc<dyn RawSubscriber>,
    /// Messages its publishers sent that never reached the recorder.
    gaps: SequenceGaps,
}

/// The bag being written and the subscriptions feeding it.
pub struct Recorder {
    /// Writes on its own thread: a slow disk never delays taking samples.
    writer: ThreadedWriter,
    selection: Selection,
    topics: Vec<Recorded>,
    /// Topics named once as not recordable.
    warned: BTreeSet<String>,
    errors: u64,
    /// Rate limit of the warning a loss gives as it happens.
    loss_warning: Throttle,
}

impl Recorder {
    pub fn new(writer: BagWriter, selection: Selection) -> Recorder {
        Recorder {
            writer: ThreadedWriter::new(writer),
            selection,
            topics: Vec::new(),
            warned: BTreeSet::new(),
            errors: 0,
            loss_warning: Throttle::new(Duration::from_secs(5)),
        }
    }

    /// Subscribes to the graph's topics that are selected and not yet recorded;
    /// returns the indexes of the new subscriptions.
    pub fn discover(&mut self, node: &mut RosNode) -> Result<Range<usize>, RecordError> {
        let first = self.topics.len();
        let graph = node.context().clone();
        for topic in ros::graph_topics(&graph) {
            self.add(node, &topic)?;
        }
        Ok(first..self.topics.len())
    }

    fn add(&mut self, node: &mut RosNode, topic: &GraphTopic) -> Result<(), RecordError> {
        let known = self.topics.iter().any(|t| t.name == topic.name);
        if known || !self.selection.wants(&topic.name) {
            return Ok(());
        }
        if !types::is_known(&topic.type_name) {
            if self.warned.insert(topic.name.clone()) {
                log::warn!(
                    "not recording {} ({}): type unknown to auv_msgs",
                    topic.name,
                    topic.type_name
                );
            }
            return Ok(());
        }
        let depth = self
            .selection
            .depth
            .unwrap_or_else(|| ros::record_depth(topic));
        let qos = ros::request_for(&topic.offered, depth);
        let Some(sub) = ros::subscribe(node, &topic.name, &topic.type_name, qos) else {
            return Ok(());
        };
        let sub = sub?;
        let id = self.writer.add_topic(TopicSpec {
            name: topic.name.clone(),
            type_name: topic.type_name.clone(),
            offered_qos: vec![topic.offered],
            schema_text: None,
        })?;
        log::info!(
            "recording {} ({}, history {depth})",
            topic.name,
            topic.type_name
        );
        self.topics.push(Recorded {
            name: topic.name.clone(),
            id,
            has_header: types::starts_with_header(&topic.type_name),
            sub: Rc::from(sub),
            gaps: SequenceGaps::default(),
        });
        Ok(())
    }

    /// The subscription of recorded topic `index` (as [`Recorder::discover`] numbers them).
    pub fn subscription(&self, index: usize) -> Rc<dyn RawSubscriber> {
        self.topics[index].sub.clone()
    }

    /// What subscription `index` received, at log time `log_ns`: written (publish time
    /// from its header stamp where it has one), its losses counted and warned about;
    /// a receive error is counted and warned about.
    pub fn take(
        &mut self,
        index: usize,
        received: Result<(Vec<u8>, SampleInfo), RuntimeError>,
        log_ns: u64,
    ) -> Result<(), RecordError> {
        let (data, info) = match received {
            Ok(r) => r,
            Err(e) => {
                self.errors += 1;
                log::warn!("{e}");
                return Ok(());
            }
        };
        let topic = &mut self.topics[index];
        let missed = topic.gaps.record(&info);
        if missed > 0
            && let Some(n) = self.loss_warning.hit()
        {
            log::warn!(
                "{}: {missed} messages before sequence number {} never reached the recorder{}",
                topic.name,
                info.sequence,
                held_back(n)
            );
        }
        let publish_ns = match topic.has_header {
            true => types::header_stamp_nanos(&data).unwrap_or(log_ns),
            false => log_ns,
        };
        self.writer.write(topic.id, log_ns, publish_ns, data)?;
        Ok(())
    }

    pub fn message_count(&self) -> u64 {
        self.writer.message_count()
    }

    /// Closes the open chunk, so a crash loses nothing written before.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        Ok(self.writer.flush()?)
    }

    /// "N dropped", and on which topics.
    pub fn dropped_text(&self) -> String {
        let dropped: u64 = self.topics.iter().map(|t| t.gaps.missed()).sum();
        let per_topic: Vec<String> = self
            .topics
            .iter()
            .filter(|t| t.gaps.missed() > 0)
            .map(|t| format!("{} {}", t.name, t.gaps.missed()))
            .collect();
        match per_topic.is_empty() {
            true => format!("{dropped} dropped"),
            false => format!("{dropped} dropped: {}", per_topic.join(", ")),
        }
    }

    /// Receive errors so far.
    pub fn errors(&self) -> u64 {
        self.errors
    }

    /// The periodic stats line.
    pub fn stats(&self) -> String {
        format!(
            "{} topics, {} messages, {:.1} MB, {}, {} receive errors",
            self.topics.len(),
            self.writer.message_count(),
            self.writer.payload_bytes() as f64 / 1e6,
            self.dropped_text(),
            self.errors
        )
    }

    /// Finishes the bag: the writer's thread drains, the files close, metadata.yaml
    /// is written.
    pub fn finish(self) -> Result<BagMetadata, RecordError> {
        Ok(self.writer.finish()?)
    }
}

/// What is due of the recorder's periodic work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Duties {
    pub discover: bool,
    pub stats: bool,
    pub flush: bool,
}

/// When the periodic work is due: discovery every [`DISCOVERY_PERIOD`] (at once at
/// start), the stats line every `stats` period, a chunk closed every `flush` period
/// when something was written since the last one.
#[derive(Debug, Clone)]
pub struct Schedule {
    stats: Option<Duration>,
    flush: Option<Duration>,
    last_discovery: Option<Instant>,
    last_stats: Instant,
    last_flush: (Instant, u64),
}

impl Schedule {
    /// Starting at `now`; a period of `None` never comes due.
    pub fn new(stats: Option<Duration>, flush: Option<Duration>, now: Instant) -> Schedule {
        Schedule {
            stats,
            flush,
            last_discovery: None,
            last_stats: now,
            last_flush: (now, 0),
        }
    }

    /// What is due at `now` with `written` messages written so far.
    pub fn due(&mut self, now: Instant, written: u64) -> Duties {
        let elapsed =
            |since: Instant, period: Duration| now.saturating_duration_since(since) >= period;
        let discover = self
            .last_discovery
            .is_none_or(|t| elapsed(t, DISCOVERY_PERIOD));
        if discover {
            self.last_discovery = Some(now);
        }
        let stats = self.stats.is_some_and(|p| elapsed(self.last_stats, p));
        if stats {
            self.last_stats = now;
        }
        let flush = self
            .flush
            .is_some_and(|p| written > self.last_flush.1 && elapsed(self.last_flush.0, p));
        if flush {
            self.last_flush = (now, written);
        }
        Duties {
            discover,
            stats,
            flush,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duties_come_due_at_their_periods() {
        let t0 = Instant::now();
        let s = Duration::from_secs(1);
        let mut sched = Schedule::new(Some(5 * s), Some(s), t0);
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        assert_eq!(
            sched.due(t0, 0),
            Duties {
                discover: true,
                ..Duties::default()
            },
            "discovery at once"
        );
        assert_eq!(sched.due(at(400), 0), Duties::default());
        assert!(sched.due(at(500), 0).discover);
        assert!(!sched.due(at(1200), 0).flush, "nothing written: no flush");
        let d = sched.due(at(1300), 3);
        assert!(d.flush && !d.stats && !d.discover);
        assert!(!sched.due(at(1400), 5).flush, "a period since the last one");
        assert!(sched.due(at(2300), 5).flush);
        assert!(sched.due(at(5000), 5).stats);
        assert!(!sched.due(at(5100), 5).stats);
    }

    #[test]
    fn periods_of_none_never_come_due() {
        let t0 = Instant::now();
        let mut sched = Schedule::new(None, None, t0);
        let later = sched.due(t0 + Duration::from_secs(3600), 1_000);
        assert!(later.discover && !later.stats && !later.flush);
    }
}
