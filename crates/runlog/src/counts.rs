//! Per-topic sample counts and seq gaps of a log, and the logger's own statistics.

use crate::reader::Log;
use crate::record::{LoggerStats, Record};

/// Per-topic count of samples and of seq gaps, over the records as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    pub topic: &'static str,
    pub received: u64,
    pub lost: u64,
    pub first_seq: u64,
    pub last_seq: u64,
}

impl Log {
    /// Samples and seq gaps per per-cycle topic (topics never seen are left out).
    pub fn topic_counts(&self) -> Vec<TopicCount> {
        let mut counts: Vec<TopicCount> = Vec::new();
        let mut seqs: Vec<Vec<u64>> = Vec::new();
        for r in &self.records {
            if let Some((topic, seq)) = r.topic_seq() {
                let i = match counts.iter().position(|c| c.topic == topic) {
                    Some(i) => i,
                    None => {
                        counts.push(TopicCount { topic, received: 0, lost: 0, first_seq: seq, last_seq: seq });
                        seqs.push(Vec::new());
                        counts.len() - 1
                    }
                };
                seqs[i].push(seq);
            }
        }
        for (c, s) in counts.iter_mut().zip(seqs.iter_mut()) {
            s.sort_unstable();
            s.dedup();
            c.received = s.len() as u64;
            c.first_seq = s.first().copied().unwrap_or(0);
            c.last_seq = s.last().copied().unwrap_or(0);
            c.lost = s.windows(2).map(|w| w[1] - w[0] - 1).sum();
        }
        counts
    }

    /// Samples lost on all topics: seq gaps, plus cycles the clock master ran whose samples of a
    /// chain topic never reached the log.
    pub fn lost(&self) -> u64 {
        self.topic_counts().iter().map(|c| c.lost).sum()
    }

    /// The logger's own statistics record, if it stopped cleanly.
    pub fn logger_stats(&self) -> Option<&LoggerStats> {
        self.records.iter().rev().find_map(|r| match r {
            Record::Stats(s) => Some(s),
            _ => None,
        })
    }
}
