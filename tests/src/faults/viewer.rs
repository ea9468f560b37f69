//! The viewer bridge's faults: the loop must not notice them (the bridge only reads), and what
//! it saved up to the fault stays readable; a restarted bridge saves the rest of the run into a
//! file of its own (`live-1.rrd`: it never overwrites the first part).

use std::path::{Path, PathBuf};

use pneuservo_viewer::rrd::{read_rrd, RrdContents};

use pneuservo_logger::{Log, Record};

use super::MAX_MISSED;

/// Where the run with a viewer fault saves its recording (`--viewer save=`).
pub fn live_rrd(log_dir: &Path) -> PathBuf {
    log_dir.join("live.rrd")
}

/// The file a restarted bridge saves into.
pub fn restarted_rrd(log_dir: &Path) -> PathBuf {
    log_dir.join("live-1.rrd")
}

/// Cycles after the fault in which a gap in the commands is the bridge's doing: the launcher
/// notices a death within 10 ms and a new bridge starts; a 50 ms stop. A loaded machine makes
/// gaps of its own at other times (the CPU-hog row): those are not the bridge's.
pub const BLAME_WINDOW_CYCLES: u64 = 500;

/// The bridge is not part of the loop: around the fault (`injected_seq`) the commands never
/// stopped for longer than the watchdog allows and the valves were never put safe.
pub fn check_unaffected(log: &Log, injected_seq: Option<u64>, why_not: &mut Vec<String>) {
    let Some(from) = injected_seq else {
        why_not.push("the cycle of the fault is unknown".into());
        return;
    };
    let to = from + BLAME_WINDOW_CYCLES;
    let commands: Vec<u64> = log
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Command(c) => Some(c.header.seq),
            _ => None,
        })
        .collect();
    let longest = commands.windows(2).filter(|w| w[1] >= from && w[0] <= to).map(|w| w[1] - w[0]).max().unwrap_or(0);
    let safe =
        log.records.iter().filter(|r| matches!(r, Record::Status(s) if s.in_safe_state() && (from..=to).contains(&s.header.seq))).count();
    if longest > MAX_MISSED || safe > 0 {
        why_not.push(format!("the loop noticed the bridge: in cycles {from}..{to} a {longest}-cycle gap in the commands, {safe} cycles in the safe state"));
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
    let Some((_, first_last)) = read(&live_rrd(log_dir), why_not) else {
        return;
    };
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
    let Some((second_first, second_last)) = read(&second, why_not) else {
        return;
    };
    if second_first < fault_seq as i64 || second_last < near_end {
        why_not.push(format!(
            "the restarted bridge recorded cycles {second_first}..{second_last}, not from after the fault ({fault_seq}) to near the end ({cycles})"
        ));
    }
}
