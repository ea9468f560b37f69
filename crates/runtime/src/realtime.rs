//! Applying `[realtime]` to the calling thread: SCHED_FIFO for a stage of the chain, and for the
//! clock master CPU affinity and mlockall. With `scheduling = "auto"` a refused FIFO priority
//! is a warning that says how to allow it and the stage runs on the normal scheduler; with
//! `"fifo"`, and for affinity and mlockall whenever asked for, a refusal is an error naming the
//! key and the kernel's reason (a rig that asked for real time should not silently run without it).

use pneuservo_core::config::realtime::{ChainStage, RealtimeSetup, Scheduling};

/// Applies `setup` for `stage` to the calling thread (and, for mlockall, the process). Whether
/// the thread ended up real-time is [`thread_is_realtime`]'s to say (it may have inherited it).
pub fn apply(setup: &RealtimeSetup, stage: ChainStage) -> anyhow::Result<()> {
    if stage == ChainStage::Clock {
        pin_and_lock(setup)?;
    }
    let Some((priority, key)) = setup.fifo_priority(stage) else { return Ok(()) };
    let highest = setup.highest_priority();
    let mut granted = set_fifo(priority).map(|()| priority);
    // A soft RLIMIT_RTPRIO below the asked priorities lowers them all by the same amount, so the
    // clock master stays above the stages.
    let limit = rtprio_limit();
    if let (Err(_), Some(limit)) = (&granted, limit.filter(|l| *l > 0 && *l < highest)) {
        let lowered = priority.saturating_sub(highest - limit).max(1);
        granted = set_fifo(lowered).map(|()| lowered);
    }
    match granted {
        Ok(p) => {
            tracing::info!(priority = p, asked = priority, "SCHED_FIFO");
            Ok(())
        }
        Err(e) => {
            let how = format!(
                "{key} = {priority}: SCHED_FIFO refused ({e}; RLIMIT_RTPRIO {}): allow it with LimitRTPRIO={highest} in the systemd unit, \
                 `@pneuservo - rtprio {highest}` in /etc/security/limits.conf, or CAP_SYS_NICE; or set realtime.scheduling = \"normal\"",
                limit.map_or("unlimited".to_string(), |l| l.to_string()),
            );
            match setup.scheduling {
                Scheduling::Fifo => anyhow::bail!(how),
                Scheduling::Auto | Scheduling::Normal => {
                    tracing::warn!("{how}; running on the normal scheduler");
                    Ok(())
                }
            }
        }
    }
}

/// Whether the calling thread runs under a real-time policy (SCHED_FIFO or SCHED_RR), set here
/// or inherited (`chrt`): such a thread must block while it waits, since `sched_yield` gives
/// the CPU to no normal task.
pub fn thread_is_realtime() -> bool {
    // SAFETY: sched_getscheduler reads the calling thread's policy (pid 0).
    let policy = unsafe { libc::sched_getscheduler(0) };
    policy == libc::SCHED_FIFO || policy == libc::SCHED_RR
}

fn set_fifo(priority: u32) -> std::io::Result<()> {
    let param = libc::sched_param { sched_priority: priority as libc::c_int };
    // SAFETY: `param` is a valid sched_param for the calling thread (pid 0).
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// The soft RLIMIT_RTPRIO (None: unlimited or unreadable).
fn rtprio_limit() -> Option<u32> {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes into `limit`.
    if unsafe { libc::getrlimit(libc::RLIMIT_RTPRIO, &mut limit) } != 0 || limit.rlim_cur == libc::RLIM_INFINITY {
        return None;
    }
    Some(limit.rlim_cur.min(99) as u32)
}

fn pin_and_lock(setup: &RealtimeSetup) -> anyhow::Result<()> {
    if !setup.cpu_affinity.is_empty() {
        // SAFETY: a zeroed cpu_set_t is an empty set; CPU_SET on numbers < 1024 (validated) stays
        // inside it; sched_setaffinity reads it for the calling thread (pid 0).
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for cpu in &setup.cpu_affinity {
                libc::CPU_SET(*cpu as usize, &mut set);
            }
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc != 0 {
            anyhow::bail!("realtime.cpu_affinity = {:?}: {}", setup.cpu_affinity, std::io::Error::last_os_error());
        }
    }
    if setup.mlockall {
        // SAFETY: mlockall takes flags only.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
            anyhow::bail!("realtime.mlockall = true: {} (raise LimitMEMLOCK)", std::io::Error::last_os_error());
        }
        tracing::info!("mlockall");
    }
    Ok(())
}
