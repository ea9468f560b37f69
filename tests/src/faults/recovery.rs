//! How long a set took to track again after a fault, told apart from what the machine did to the
//! loop later: on a shared 2-core VM the loop stalls now and then (another set beside it, the
//! compiler), and such a stall seconds after the fault throws the error off for a moment in a run
//! with no fault at all. Charging that to the fault made the restart tests fail on a busy CI
//! machine although the set had tracked again within milliseconds. The rule: every excursion
//! within [`RECOVERY_WINDOW_S`] of the gap is the fault's, and so is any later one that lasts
//! longer than that; a later one over within it is counted, not charged.

/// The fault gets this long to bring the error back; every excursion that starts within it is
/// the fault's.
pub const RECOVERY_WINDOW_S: f64 = 2.0;

/// A later excursion that starts this soon after a missed cycle (outside the fault's gap) is
/// counted as a stall's. Not every stall shows as a missed cycle in the log (CI once had one
/// 0.1 s before the end of a run without any), so a short later excursion is never the fault's.
pub const STALL_LEAD_S: f64 = 0.1;

/// What the errors after a fault say.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recovery {
    /// From the end of the gap (or the fault) to the end of the last excursion charged to the
    /// fault, s; None: the error never came back within the bound.
    pub recovery_s: Option<f64>,
    /// Excursions later than [`RECOVERY_WINDOW_S`] after the fault and over within it: not the
    /// fault's (a fault that spoils the tracking again later does so for longer); of them,
    /// `stall_excursions` followed a missed cycle.
    pub later_excursions: usize,
    /// Later excursions right after a stall of the loop (a missed cycle just before).
    pub stall_excursions: usize,
}

/// `errors` are (cycle, |error| m) in cycle order from `back_from` on; `missed` the cycles
/// (sorted) in which the clock master got no command in time, outside the fault's gap.
pub fn judge_recovery(errors: &[(u64, f64)], allowed_m: f64, back_from: u64, period_s: f64, missed: &[u64]) -> Recovery {
    let window = (RECOVERY_WINDOW_S / period_s).round() as u64;
    let lead = (STALL_LEAD_S / period_s).round() as u64;
    let Some(&(last_seq, _)) = errors.last() else { return Recovery { recovery_s: None, stall_excursions: 0, later_excursions: 0 } };
    let mut recovered_at = None::<u64>;
    let (mut stall_excursions, mut later_excursions) = (0, 0);
    let mut i = 0;
    while i < errors.len() {
        if errors[i].1 <= allowed_m {
            recovered_at.get_or_insert(errors[i].0);
            i += 1;
            continue;
        }
        let start = errors[i].0;
        while i < errors.len() && errors[i].1 > allowed_m {
            i += 1;
        }
        // The first good cycle after the excursion (None: it lasts to the end of the log).
        let end = errors.get(i).map(|e| e.0);
        let after_window = start >= back_from + window;
        let stalled_before = missed.iter().any(|&m| m <= start && start - m <= lead);
        let over_in_time = end.map_or(last_seq - start < window, |e| e - start <= window);
        if recovered_at.is_some() && after_window && over_in_time {
            later_excursions += 1;
            stall_excursions += usize::from(stalled_before);
            continue;
        }
        recovered_at = end;
    }
    Recovery { recovery_s: recovered_at.map(|k| (k - back_from) as f64 * period_s), stall_excursions, later_excursions }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: f64 = 0.001;

    /// Errors from cycle 1000 for 6000 cycles, 0.1 mm, with `bad` ranges at 5 mm.
    fn errors(bad: &[(u64, u64)]) -> Vec<(u64, f64)> {
        (1000..7000).map(|k| (k, if bad.iter().any(|&(a, b)| (a..b).contains(&k)) { 5e-3 } else { 1e-4 })).collect()
    }

    #[test]
    fn an_error_back_at_once_recovers_at_once() {
        let r = judge_recovery(&errors(&[]), 1e-3, 1000, P, &[]);
        assert_eq!(r, Recovery { recovery_s: Some(0.0), stall_excursions: 0, later_excursions: 0 });
    }

    #[test]
    fn the_excursion_after_the_gap_is_the_recovery() {
        let r = judge_recovery(&errors(&[(1000, 1500)]), 1e-3, 1000, P, &[]);
        assert_eq!(r.recovery_s, Some(0.5));
    }

    #[test]
    fn an_excursion_within_the_window_is_the_faults_even_after_a_stall() {
        let r = judge_recovery(&errors(&[(1000, 1100), (2500, 3700)]), 1e-3, 1000, P, &[2490]);
        assert_eq!(r, Recovery { recovery_s: Some(2.7), stall_excursions: 0, later_excursions: 0 });
    }

    #[test]
    fn a_late_excursion_right_after_a_stall_is_the_stalls() {
        let r = judge_recovery(&errors(&[(1000, 1100), (5000, 5400)]), 1e-3, 1000, P, &[4950]);
        assert_eq!(r, Recovery { recovery_s: Some(0.1), stall_excursions: 1, later_excursions: 1 });
        // Also when the log ends inside it.
        let r = judge_recovery(&errors(&[(6800, 7000)]), 1e-3, 1000, P, &[6790]);
        assert_eq!(r, Recovery { recovery_s: Some(0.0), stall_excursions: 1, later_excursions: 1 });
    }

    #[test]
    fn a_short_late_excursion_without_a_stall_is_counted_but_not_the_faults() {
        let r = judge_recovery(&errors(&[(5000, 5400)]), 1e-3, 1000, P, &[4000]);
        assert_eq!(r, Recovery { recovery_s: Some(0.0), stall_excursions: 0, later_excursions: 1 });
    }

    #[test]
    fn a_late_excursion_that_does_not_end_in_time_is_the_faults() {
        let r = judge_recovery(&errors(&[(3500, 6000)]), 1e-3, 1000, P, &[3490]);
        assert_eq!(r.recovery_s, Some(5.0));
    }

    #[test]
    fn an_error_that_never_comes_back_never_recovers() {
        let r = judge_recovery(&errors(&[(1000, 7000)]), 1e-3, 1000, P, &[]);
        assert_eq!(r.recovery_s, None);
        let r = judge_recovery(&[], 1e-3, 1000, P, &[]);
        assert_eq!(r.recovery_s, None);
    }
}
