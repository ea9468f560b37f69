//! CPU time of this process (all threads: the caller's and the SDK's batcher/encoder/sink
//! threads), for the viewer bridge's budget (< 10 % of one core at 1 kHz).

use std::time::Duration;

fn clock(id: libc::clockid_t) -> Duration {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; clock_gettime writes only into it.
    let rc = unsafe { libc::clock_gettime(id, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(u64::try_from(ts.tv_sec).unwrap_or(0), u32::try_from(ts.tv_nsec).unwrap_or(0))
}

/// CPU time used by the whole process so far.
pub fn process_cpu_time() -> Duration {
    clock(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time used by the calling thread so far.
pub fn thread_cpu_time() -> Duration {
    clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// What the kernel did for this process: user and system CPU time, page faults, context switches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Usage {
    pub user: Duration,
    pub system: Duration,
    pub minor_faults: u64,
    pub voluntary_switches: u64,
    pub involuntary_switches: u64,
}

/// `getrusage(RUSAGE_SELF)`: all threads of this process.
pub fn usage() -> Usage {
    // SAFETY: an all-zero rusage is a valid value; getrusage writes only into it.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `ru` is a valid, writable rusage.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return Usage::default();
    }
    let tv = |t: libc::timeval| Duration::from_micros(u64::try_from(t.tv_sec).unwrap_or(0) * 1_000_000 + u64::try_from(t.tv_usec).unwrap_or(0));
    Usage {
        user: tv(ru.ru_utime),
        system: tv(ru.ru_stime),
        minor_faults: u64::try_from(ru.ru_minflt).unwrap_or(0),
        voluntary_switches: u64::try_from(ru.ru_nvcsw).unwrap_or(0),
        involuntary_switches: u64::try_from(ru.ru_nivcsw).unwrap_or(0),
    }
}
