//! Messages lost between a writer and this reader, from the writers' sequence
//! numbers: each writer numbers its messages 1, 2, 3, ...; a jump forward by n + 1 is
//! n messages this reader never got (dropped by a best-effort link, overwritten in a
//! full history, or never delivered before the reader matched).

use crate::SampleInfo;
use std::collections::HashMap;

#[derive(Debug, Clone, Default)]
pub struct SequenceGaps {
    last: HashMap<[u8; 16], i64>,
    missed: u64,
}

impl SequenceGaps {
    /// Accounts for one received message; returns how many were missed just before
    /// it. A writer's first message counts nothing before it (the reader may have
    /// joined late), and a sequence number going backwards (a restarted writer
    /// reusing its GID) starts that writer again.
    pub fn record(&mut self, info: &SampleInfo) -> u64 {
        let missed = match self.last.insert(info.writer, info.sequence) {
            Some(prev) if info.sequence > prev => (info.sequence - prev - 1) as u64,
            _ => 0,
        };
        self.missed += missed;
        missed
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
}
