//! The viewer bridge's faults: the loop must not notice them (the bridge only reads), and what
//! it saved up to the fault stays readable; a restarted bridge saves the rest of the run into a
//! file of its own (`live-1.rrd`: it never overwrites the first part).

use std::path::{Path, PathBuf};

use pneuservo_viewer::rrd::{read_rrd, RrdContents};

use super::{Safety, MAX_MISSED};

/// Where the run with a viewer fault saves its recording (`--viewer save=`).
pub fn live_rrd(log_dir: &Path) -> PathBuf {
    log_dir.join("live.rrd")
}

/// The file a restarted bridge saves into.
pub fn restarted_rrd(log_dir: &Path) -> PathBuf {
    log_dir.join("live-1.rrd")
}

/// The bridge is not part of the loop: the commands never stopped and the valves were never put
/// safe.
pub fn check_unaffected(safety: &Safety, why_not: &mut Vec<String>) {
    if safety.longest_gap_cycles > MAX_MISSED || safety.safe_statuses > 0 {
        why_not.push(format!(
            "the loop noticed the bridge: a {}-cycle gap in the commands, {} cycles in the safe state",
            safety.longest_gap_cycles, safety.safe_statuses
        ));
    }
}

/// The cycles (`seq`) a recording covers: the lowest first and the highest last cycle of its
/// series.
fn seq_span(rrd: &RrdContents) -> Option<(i64, i64)> {
    let first = rrd.series.values().filter_map(|s| s.seq.first().copied()).min()?;
    let last = rrd.series.values().filter_map(|s| s.seq.last().copied()).max()?;
    Some((first, last))
}

fn read(path: &Path, why_not: &mut Vec<String>) -> Option<(i64, i64)> {
    match read_rrd(path) {
        Ok(rrd) => {
            let span = seq_span(&rrd);
            if span.is_none() {
                why_not.push(format!("{}: no series", path.display()));
            }
            span
        }
        Err(e) => {
            why_not.push(format!("{} unreadable: {e}", path.display()));
            None
        }
    }
}

/// The first recording reads back and covers the run up to the fault (`fault_seq`); if the
/// bridge was `restarted`, the second one reads back and covers the rest of the run up to its
/// last second, else the first one does.
pub fn check_recordings(log_dir: &Path, restarted: bool, fault_seq: u64, cycles: u64, why_not: &mut Vec<String>) {
    // What a bridge had not yet flushed when it was killed, and the last second (the run may end
    // before a bridge's last batch), are not asked for.
    let before_fault = fault_seq.saturating_sub(1000) as i64;
    let near_end = cycles.saturating_sub(1000) as i64;
    let Some((_, first_last)) = read(&live_rrd(log_dir), why_not) else { return };
    if first_last < before_fault {
        why_not.push(format!("live.rrd ends at cycle {first_last}, before {before_fault} (the fault at {fault_seq})"));
    }
    let second = restarted_rrd(log_dir);
    if !restarted {
        if first_last < near_end {
            why_not.push(format!("live.rrd ends at cycle {first_last} of {cycles}"));
        }
        return;
    }
    let Some((second_first, second_last)) = read(&second, why_not) else { return };
    if second_first < fault_seq as i64 || second_last < near_end {
        why_not.push(format!("the restarted bridge recorded cycles {second_first}..{second_last}, not from after the fault ({fault_seq}) to near the end ({cycles})"));
    }
}
