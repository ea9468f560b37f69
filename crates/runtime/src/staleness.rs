//! The chain's one staleness rule: a sample of cycle k is current while cycle k is the newest
//! cycle the clock master has begun, and stale as soon as measurement k + 1 is out.
//!
//! The clock master owns the rule: it begins each cycle (measurement k starts cycle k), it ends
//! it (real time: the command of cycle k must be there by t0 + (k + 1) Ts, the very moment cycle
//! k + 1 begins), and it is the last to judge, because only the command it applies reaches a
//! valve. The others follow it rather than keep rules of their own:
//! * the controller skips a state estimate that is already stale (and the runtime's
//!   [`crate::stage::InputPolicy::Newest`] keeps only the newest that queued up), so it never
//!   computes a command the clock master would drop;
//! * the estimator and the observer judge nothing: their filters must see every cycle in order,
//!   so a late input is still stepped on and a lost one is counted as a gap;
//! * a side input (the friction estimate) must be of the same cycle as the input it goes with; how
//!   long it is waited for is the stage's budget within that cycle, not a second rule.

/// How a sample of cycle `seq` stands against the newest cycle begun.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freshness {
    /// Of the cycle in force: it may still act.
    Current,
    /// Of a cycle that has ended: too late for anything.
    Stale,
    /// Of a cycle not begun yet: no genuine sample is, so it is not acted on either.
    Ahead,
}

/// The rule itself; `newest_cycle` is the seq of the clock master's newest measurement.
pub fn freshness(seq: u64, newest_cycle: u64) -> Freshness {
    match seq.cmp(&newest_cycle) {
        std::cmp::Ordering::Equal => Freshness::Current,
        std::cmp::Ordering::Less => Freshness::Stale,
        std::cmp::Ordering::Greater => Freshness::Ahead,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_cycle_in_force_is_current() {
        assert_eq!(freshness(7, 7), Freshness::Current);
        assert_eq!(freshness(6, 7), Freshness::Stale);
        assert_eq!(freshness(0, u64::MAX), Freshness::Stale);
        assert_eq!(freshness(8, 7), Freshness::Ahead);
    }
}
