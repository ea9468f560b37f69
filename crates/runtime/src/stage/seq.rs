//! Following the seq of a stage's input: every stage counts lost cycles the same way and starts
//! afresh when the clock master restarts.

/// What one input's seq says about the ones before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqEvent {
    /// The first input, or the one right after the last.
    InOrder,
    /// `missing` cycles between the last input and this one never arrived.
    Gap { missing: u64 },
    /// The seq did not advance: a new run of the clock master started, the stage must reset.
    Restart { last: u64 },
}

/// The seq of the last input and the counters over the run.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SeqTracker {
    pub last: Option<u64>,
    /// Cycles lost (summed over all gaps).
    pub gaps: u64,
    pub restarts: u64,
}

impl SeqTracker {
    pub fn new() -> SeqTracker {
        SeqTracker::default()
    }

    pub fn observe(&mut self, seq: u64) -> SeqEvent {
        let event = match self.last {
            Some(last) if seq <= last => {
                self.restarts += 1;
                SeqEvent::Restart { last }
            }
            Some(last) if seq > last + 1 => {
                let missing = seq - last - 1;
                self.gaps += missing;
                SeqEvent::Gap { missing }
            }
            _ => SeqEvent::InOrder,
        };
        self.last = Some(seq);
        event
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_seqs_are_in_order() {
        let mut t = SeqTracker::new();
        for seq in 0..5 {
            assert_eq!(t.observe(seq), SeqEvent::InOrder);
        }
        assert_eq!((t.last, t.gaps, t.restarts), (Some(4), 0, 0));
    }

    #[test]
    fn the_first_seq_need_not_be_zero() {
        let mut t = SeqTracker::new();
        assert_eq!(t.observe(41), SeqEvent::InOrder);
        assert_eq!(t.gaps, 0);
    }

    #[test]
    fn gaps_are_summed_over_the_run() {
        let mut t = SeqTracker::new();
        t.observe(0);
        assert_eq!(t.observe(3), SeqEvent::Gap { missing: 2 });
        assert_eq!(t.observe(4), SeqEvent::InOrder);
        assert_eq!(t.observe(10), SeqEvent::Gap { missing: 5 });
        assert_eq!(t.gaps, 7);
    }

    #[test]
    fn a_seq_that_goes_back_or_repeats_is_a_restart_not_a_gap() {
        let mut t = SeqTracker::new();
        t.observe(100);
        assert_eq!(t.observe(0), SeqEvent::Restart { last: 100 });
        assert_eq!(t.observe(1), SeqEvent::InOrder);
        assert_eq!(t.observe(1), SeqEvent::Restart { last: 1 });
        assert_eq!((t.gaps, t.restarts, t.last), (0, 2, Some(1)));
    }
}
