//! The fault suite's live-change rows: `pneuservo set` (the real command, as an operator runs it)
//! while the controller is being restarted, two operators at once, and a burst of requests at
//! once. What must hold beside the safety checks of every row: no request is lost silently (each
//! either was taken, its generation in the log, or failed with a reason, nothing of it in force),
//! no two requests got one generation, and the set ends running the newest change.

use std::path::Path;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};

use pneuservo_interfaces::samples::CommandMode;
use pneuservo_logger::{Log, Record};
use serde::Serialize;

use crate::bin_dir;

/// What one `pneuservo set` did.
#[derive(Debug, Clone, Serialize)]
pub struct Request {
    pub sets: Vec<String>,
    pub ok: bool,
    pub stdout: String,
    pub stderr: String,
}

impl Request {
    /// The generation the command says it published ("(change N)" when taken, "change N (" in a
    /// failure after publishing).
    pub fn generation(&self) -> Option<u64> {
        let text = if self.ok { &self.stdout } else { &self.stderr };
        let rest = if self.ok { text.split("(change ").nth(1)? } else { text.split("change ").skip(1).find(|r| r.contains("was published"))? };
        rest.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
    }

    pub fn rate_limited(&self) -> bool {
        !self.ok && self.stderr.contains("rate limited")
    }
}

/// The keys of request `i` of a burst: the controller kind, alternately (both designs are kept
/// ready by the launcher, so each change is as quick as a change can be).
pub fn burst_sets(i: usize) -> Vec<String> {
    vec![format!("controller.kind={}", if i % 2 == 0 { "mss" } else { "lugre" })]
}

/// Starts `pneuservo set` in `domain` with `sets`, its output into files of `dir` (a thousand
/// children would hold two thousand pipes).
pub fn spawn(domain: &str, sets: &[String], dir: &Path, n: usize) -> std::io::Result<(Child, Vec<String>)> {
    let (out, err) = (dir.join(format!("set{n}.out")), dir.join(format!("set{n}.err")));
    let mut command = Command::new(bin_dir().join("pneuservo"));
    // An operator's command runs on the normal scheduler, even when the suite runs under `chrt -f`.
    // SAFETY: between fork and exec the child only changes its own scheduling policy.
    unsafe {
        command.pre_exec(|| {
            super::to_normal_scheduler();
            Ok(())
        });
    }
    let child = command
        .arg("set")
        .arg("--domain")
        .arg(domain)
        .args(sets)
        .env("RUST_LOG", "off")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(out)?)
        .stderr(std::fs::File::create(err)?)
        .spawn()?;
    Ok((child, sets.to_vec()))
}

/// Waits for every request started by [`spawn`] and reads what it printed.
pub fn collect(children: Vec<(Child, Vec<String>)>, dir: &Path) -> Vec<Request> {
    children
        .into_iter()
        .enumerate()
        .map(|(n, (mut child, sets))| {
            let ok = child.wait().is_ok_and(|s| s.success());
            let read = |ext: &str| std::fs::read_to_string(dir.join(format!("set{n}.{ext}"))).unwrap_or_default();
            Request { sets, ok, stdout: read("out"), stderr: read("err") }
        })
        .collect()
}

/// What the requests and the log say; the failures go into `why_not`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ChangeCounts {
    pub requests: usize,
    pub taken: usize,
    pub rate_limited: usize,
    pub other_failures: usize,
    pub logged_changes: usize,
}

pub fn judge(requests: &[Request], log: &Log, why_not: &mut Vec<String>) -> ChangeCounts {
    let logged: Vec<(u64, u64, String)> = log
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Change(c) => Some((c.generation, c.start_seq, c.text.clone())),
            _ => None,
        })
        .collect();
    let mut counts = ChangeCounts { requests: requests.len(), logged_changes: logged.len(), ..ChangeCounts::default() };
    let mut generations = Vec::new();
    for r in requests {
        if r.ok {
            counts.taken += 1;
        } else if r.rate_limited() {
            counts.rate_limited += 1;
        } else {
            counts.other_failures += 1;
        }
        if !r.ok && r.stderr.trim().is_empty() {
            why_not.push(format!("`pneuservo set {}` failed without a word", r.sets.join(" ")));
        }
        match r.generation() {
            Some(g) => {
                if !logged.iter().any(|(lg, _, _)| *lg == g) {
                    why_not.push(format!("`pneuservo set {}` published change {g}, which the log does not hold", r.sets.join(" ")));
                }
                generations.push(g);
            }
            None if r.ok => why_not.push(format!("`pneuservo set {}` succeeded without naming its change: {}", r.sets.join(" "), r.stdout.trim())),
            None => {}
        }
    }
    generations.sort_unstable();
    if generations.windows(2).any(|w| w[0] == w[1]) {
        why_not.push(format!("two requests published one generation: {generations:?}"));
    }
    // A change in the log no request owns was published by nobody we know of.
    for (g, _, _) in &logged {
        if !generations.contains(g) {
            why_not.push(format!("change {g} is in the log but no request says it published it"));
        }
    }
    if counts.taken == 0 {
        why_not.push("no request was taken".into());
    }
    check_final_kind(&logged, log, why_not);
    counts
}

/// The set runs the newest change's controller kind from its cycle on (the trace's mode shows it).
fn check_final_kind(logged: &[(u64, u64, String)], log: &Log, why_not: &mut Vec<String>) {
    let Some((g, start, text)) = logged.iter().max_by_key(|(g, _, _)| *g) else { return };
    let kind = if text.contains("kind = \"mss\"") {
        CommandMode::Mss
    } else if text.contains("kind = \"lugre\"") {
        CommandMode::Lugre
    } else {
        return;
    };
    let modes: Vec<(u64, Option<CommandMode>)> = log
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Trace(t) if t.header.seq > *start => Some((t.header.seq, CommandMode::try_from(t.mode).ok())),
            _ => None,
        })
        .collect();
    let wrong = modes.iter().filter(|(_, m)| !(*m == Some(kind) || (kind == CommandMode::Lugre && *m == Some(CommandMode::LugreFallbackMss)))).count();
    if modes.is_empty() {
        why_not.push(format!("no command after change {g} came in force at cycle {start}"));
    } else if wrong > 0 {
        why_not.push(format!("{wrong} of {} commands after change {g} (cycle {start}) ran another controller kind than its {kind:?}", modes.len()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(ok: bool, stdout: &str, stderr: &str) -> Request {
        Request { sets: vec!["controller.kind=mss".into()], ok, stdout: stdout.into(), stderr: stderr.into() }
    }

    #[test]
    fn the_generation_is_read_off_what_the_command_printed() {
        let taken = request(true, "set controller.kind = \"mss\" (change 7): in force from cycle 9 (the set was at cycle 3); taken by plant", "");
        assert_eq!(taken.generation(), Some(7));
        let published = request(false, "", "Error: cannot change controller.kind=mss in domain `d`\n\nCaused by:\n    change 4 (controller.kind = \"mss\") from cycle 12 was published, but not every process took it: controller: no answer");
        assert_eq!(published.generation(), Some(4));
        let limited = request(false, "", "Error: cannot change controller.kind=mss in domain `d`\n\nCaused by:\n    rate limited: another `pneuservo set` was changing the set");
        assert_eq!((limited.generation(), limited.rate_limited()), (None, true));
    }
}
