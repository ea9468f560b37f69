//! The logger's disk fills up mid-run: its file may grow only [`ROOM`] more bytes (RLIMIT_FSIZE
//! on the running logger, set with prlimit(2), which needs no root for a process of the same
//! user). The logger is not in the loop: the valves must never have been left without a command
//! longer than the watchdog allows, the run must end naming the logger and the full disk, and the
//! log must read back up to the limit.

use std::path::Path;

use pneuservo_interfaces::Role;
use pneuservo_launcher::UpReport;
use pneuservo_logger::Log;

use super::{Fault, Outcome, Safety};

/// Bytes the log may still grow by when the limit is set (a few hundred ms of a 1 kHz run).
pub const ROOM: u64 = 256 * 1024;

/// The run's log in `log_dir` (the one `.pnlog` there).
pub fn log_in(log_dir: &Path) -> Option<std::path::PathBuf> {
    std::fs::read_dir(log_dir).ok()?.flatten().map(|e| e.path()).find(|p| p.extension().is_some_and(|e| e == "pnlog"))
}

/// Lets the log of the logger `pid` grow only [`ROOM`] more bytes.
pub fn limit_file_size(pid: u32, log_dir: &Path) -> std::io::Result<()> {
    let log = log_in(log_dir).ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, format!("no log in {}", log_dir.display())))?;
    let size = std::fs::metadata(&log)?.len();
    let mut old = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: prlimit(2) reads `old` only as an output; the pid is our own logger's.
    if unsafe { libc::prlimit(pid as libc::pid_t, libc::RLIMIT_FSIZE, std::ptr::null(), &mut old) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    // Only the soft limit, lowered: allowed without privileges.
    let new = libc::rlimit { rlim_cur: size + ROOM, rlim_max: old.rlim_max };
    // SAFETY: as above, `new` is a valid rlimit.
    if unsafe { libc::prlimit(pid as libc::pid_t, libc::RLIMIT_FSIZE, &new, std::ptr::null_mut()) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

pub const EXPECTED: &str = "the run ends naming the logger's full disk; the log reads back up to it; the loop never without commands";

/// Judges a run whose logger's disk filled up: `run` is what `up` returned.
pub fn judge(kind: &str, run: &anyhow::Result<UpReport>, log_dir: &Path) -> Outcome {
    let mut o = Outcome::failed(Fault::DiskFull.name(), kind, EXPECTED);
    match run {
        Ok(_) => o.why_not.push("the run did not fail".into()),
        Err(e) => {
            let text = format!("{e:#}");
            if !(text.contains(Role::Logger.name()) && text.contains("no space")) {
                o.why_not.push(format!("the error does not name the logger's full disk: {text}"));
            }
        }
    }
    let Some(path) = log_in(log_dir) else {
        o.why_not.push("no log".into());
        return o;
    };
    match Log::read(&path) {
        Ok(log) => {
            let safety = Safety::of(&log);
            safety.check(&mut o.why_not);
            o.cycles_to_safe = safety.cycles_to_safe;
            o.longest_gap_cycles = safety.longest_gap_cycles;
            o.non_finite_commands = safety.non_finite_commands;
            o.lost_samples = log.lost();
            if log.records.is_empty() {
                o.why_not.push("an empty log".into());
            }
            if o.lost_samples > 0 {
                o.why_not.push(format!("{} samples lost before the disk was full", o.lost_samples));
            }
            eprintln!("disk full: {} records read back, the log ends {:?}", log.records.len(), log.end);
        }
        Err(e) => o.why_not.push(format!("log unreadable: {e}")),
    }
    o.survived = o.why_not.is_empty();
    o
}
