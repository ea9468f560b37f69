//! Per-topic sample counts and seq gaps of a log, and the logger's own statistics.

use pneuservo_interfaces::samples::CycleFlags;
use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, MEASUREMENT, OBSERVER_FRICTION, PLANT_TRUTH};

use crate::reader::Log;
use crate::record::{LoggerStats, Record};

/// The per-cycle topics in the order a cycle passes them, the order `topic_counts` lists them in.
fn chain_order() -> [&'static str; 7] {
    [
        PLANT_TRUTH.short_name(),
        MEASUREMENT.short_name(),
        ESTIMATOR_STATE.short_name(),
        OBSERVER_FRICTION.short_name(),
        CONTROLLER_TRACE.short_name(),
        CONTROLLER_COMMAND.short_name(),
        IO_STATUS.short_name(),
    ]
}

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
    /// Samples and seq gaps per per-cycle topic, in the chain's order (topics never seen are left
    /// out).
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
        let resumed = self.resumed_cycles();
        for (c, s) in counts.iter_mut().zip(seqs.iter_mut()) {
            s.sort_unstable();
            s.dedup();
            c.received = s.len() as u64;
            c.first_seq = s.first().copied().unwrap_or(0);
            c.last_seq = s.last().copied().unwrap_or(0);
            // Before a cycle a restarted clock master resumed at, its topics had no cycles to send.
            let by_cycle = [MEASUREMENT.short_name(), PLANT_TRUTH.short_name(), IO_STATUS.short_name()].contains(&c.topic);
            c.lost = s.windows(2).filter(|w| !(by_cycle && resumed.contains(&w[1]))).map(|w| w[1] - w[0] - 1).sum();
        }
        // The logger's subscribers drain in no fixed order, so the first record of each topic
        // does not say where it comes in the chain: two identical runs must list the same rows.
        let order = chain_order();
        counts.sort_by_key(|c| order.iter().position(|t| *t == c.topic).unwrap_or(order.len()));
        counts
    }

    /// The cycles a clock master started again mid-run picked up at (flagged `RESUMED`).
    pub fn resumed_cycles(&self) -> Vec<u64> {
        let mut resumed: Vec<u64> = self
            .records
            .iter()
            .filter_map(|r| match r {
                Record::Measurement(m) if m.status.contains(CycleFlags::RESUMED) => Some(m.header.seq),
                Record::Status(s) if s.flags.contains(CycleFlags::RESUMED) => Some(s.header.seq),
                _ => None,
            })
            .collect();
        resumed.sort_unstable();
        resumed.dedup();
        resumed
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

#[cfg(test)]
mod tests {
    use pneuservo_interfaces::samples::CycleFlags;
    use pneuservo_interfaces::{CycleHeader, IoStatus, Measurement, PlantTruth};

    use crate::header::{LogHeader, FORMAT_VERSION};
    use crate::reader::{Log, LogEnd};
    use crate::record::Record;

    fn log_of(records: Vec<Record>) -> Log {
        let header = LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 0, domain: "d".into(), config_toml: String::new(), writer: "test".into(), design: None };
        Log { header, records, end: LogEnd::Clean }
    }

    #[test]
    fn the_cycles_before_a_resumed_clock_master_are_not_lost_and_a_real_gap_still_is() {
        let mut records = Vec::new();
        for (seq, resumed) in [(0u64, false), (1, false), (2, false), (500, true), (501, false), (503, false)] {
            let header = CycleHeader::new(seq, 1_000_000);
            let flags = if resumed { CycleFlags::RESUMED } else { CycleFlags::empty() };
            records.push(Record::Truth(PlantTruth { header, ..PlantTruth::default() }));
            records.push(Record::Measurement(Measurement { header, status: flags, ..Measurement::default() }));
            records.push(Record::Status(IoStatus { header, flags, ..IoStatus::default() }));
        }
        let log = log_of(records);
        assert_eq!(log.resumed_cycles(), vec![500]);
        for c in log.topic_counts() {
            assert_eq!(c.lost, 1, "{}: only the gap at 502 is a loss", c.topic);
        }
        assert_eq!(log.lost(), 3);
    }

    #[test]
    fn topics_are_listed_in_the_chain_order_whatever_the_order_they_were_logged_in() {
        let header = CycleHeader::new(0, 1_000_000);
        let status_first = vec![
            Record::Status(IoStatus { header, ..IoStatus::default() }),
            Record::Measurement(Measurement { header, ..Measurement::default() }),
            Record::Truth(PlantTruth { header, ..PlantTruth::default() }),
        ];
        let mut truth_first = status_first.clone();
        truth_first.reverse();
        let names = |log: Log| log.topic_counts().iter().map(|c| c.topic).collect::<Vec<_>>();
        assert_eq!(names(log_of(status_first)), vec!["plant/truth", "io/measurement", "io/status"]);
        assert_eq!(names(log_of(truth_first)), vec!["plant/truth", "io/measurement", "io/status"]);
    }
}
