//! Messages lost between a writer and this reader, from the writers' sequence
//! numbers: each writer numbers its messages 1, 2, 3, ...; a jump forward by n + 1 is
//! n messages this reader never got (dropped by a best-effort link, overwritten in a
//! full history, or never delivered before the reader matched), unless one of them
//! still arrives later (delivered out of order), when it is taken back.

use crate::SampleInfo;
use std::collections::{BTreeSet, HashMap};

/// The missing sequence numbers remembered per writer, to recognise late arrivals.
const REMEMBERED: usize = 1024;

#[derive(Debug, Clone)]
struct Writer {
    /// The lowest sequence number heard since the writer was (re)started.
    first: i64,
    last: i64,
    missing: BTreeSet<i64>,
}

impl Writer {
    /// A writer first heard at `seq`.
    fn at(seq: i64) -> Writer {
        Writer {
            first: seq,
            last: seq,
            missing: BTreeSet::new(),
        }
    }
}

#[derive(Debug, Clone, Default)]
pub struct SequenceGaps {
    writers: HashMap<[u8; 16], Writer>,
    missed: u64,
}

impl SequenceGaps {
    /// Accounts for one received message; returns how many were missed just before
    /// it. A writer's first message counts nothing before it (the reader may have
    /// joined late); a sequence number counted missed that arrives after all is
    /// taken back; one from before the first heard (delivered after it) counts
    /// nothing; a repeat of one already received (a restarted writer reusing its GID)
    /// starts that writer again.
    pub fn record(&mut self, info: &SampleInfo) -> u64 {
        let seq = info.sequence;
        let Some(w) = self.writers.get_mut(&info.writer) else {
            self.writers.insert(info.writer, Writer::at(seq));
            return 0;
        };
        if seq > w.last {
            let missed = (seq - w.last - 1) as u64;
            w.missing.extend((w.last + 1..seq).rev().take(REMEMBERED));
            while w.missing.len() > REMEMBERED {
                w.missing.pop_first();
            }
            w.last = seq;
            self.missed += missed;
            missed
        } else {
            if w.missing.remove(&seq) {
                self.missed -= 1;
            } else if seq < w.first {
                w.first = seq;
            } else {
                *w = Writer::at(seq);
            }
            0
        }
    }

    /// Messages missed so far, all writers together.
    pub fn missed(&self) -> u64 {
        self.missed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(writer: u8, sequence: i64) -> SampleInfo {
        SampleInfo {
            writer: [writer; 16],
            sequence,
            source_timestamp_ns: None,
        }
    }

    #[test]
    fn gaps_per_writer() {
        let mut g = SequenceGaps::default();
        // Writer 1 joined at 5: nothing counted before; then 7 skips 6.
        assert_eq!(g.record(&info(1, 5)), 0);
        assert_eq!(g.record(&info(1, 7)), 1);
        // Writer 2 interleaved, without gaps.
        assert_eq!(g.record(&info(2, 1)), 0);
        assert_eq!(g.record(&info(2, 2)), 0);
        assert_eq!(g.record(&info(1, 11)), 3);
        // A restarted writer.
        assert_eq!(g.record(&info(2, 1)), 0);
        assert_eq!(g.missed(), 4);
    }

    #[test]
    fn a_message_delivered_late_is_not_missed() {
        let mut g = SequenceGaps::default();
        for (seq, missed_before) in [(1, 0), (3, 1), (2, 0), (5, 1), (4, 0), (6, 0)] {
            assert_eq!(g.record(&info(1, seq)), missed_before, "at {seq}");
        }
        assert_eq!(g.missed(), 0, "every message arrived");
        // The first two of a writer reordered: the one before the first heard is late.
        for (seq, missed_before) in [(8, 0), (7, 0), (9, 0)] {
            assert_eq!(g.record(&info(2, seq)), missed_before, "at {seq}");
        }
        assert_eq!(g.missed(), 0);
        // A repeat of one already received is not a late arrival: a restart.
        assert_eq!(g.record(&info(1, 3)), 0);
        assert_eq!(g.record(&info(1, 5)), 1);
        assert_eq!(g.missed(), 1);
    }
}
