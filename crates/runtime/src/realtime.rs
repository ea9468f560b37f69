//! Applying `[realtime]` to the calling thread: CPU affinity, SCHED_FIFO, mlockall. Each step
//! that the kernel refuses is an error naming the key and the kernel's reason (a rig that asked
//! for real time should not silently run without it).

use pneuservo_core::config::realtime::RealtimeSetup;

/// Applies `setup` to the calling thread (and, for mlockall, the process).
pub fn apply(setup: &RealtimeSetup) -> anyhow::Result<()> {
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
    }
    if let Some(priority) = setup.fifo_priority {
        let param = libc::sched_param { sched_priority: priority as libc::c_int };
        // SAFETY: `param` is a valid sched_param for the calling thread (pid 0).
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
            anyhow::bail!("realtime.fifo_priority = {priority}: {} (raise LimitRTPRIO or grant CAP_SYS_NICE)", std::io::Error::last_os_error());
        }
    }
    if setup.fifo_priority.is_some() || setup.mlockall || !setup.cpu_affinity.is_empty() {
        tracing::info!(?setup, "real-time settings applied");
    }
    Ok(())
}
