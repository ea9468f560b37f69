//! One live change at a time per domain: `pneuservo set` holds an exclusive `flock(2)` on a file
//! named after the domain from reading the running config until the run files hold its change.
//! Two operators at once are served one after the other (each change gets the next generation,
//! none is built on a config the other is replacing); a request that cannot get the lock within
//! its wait is refused, saying so, with nothing published. So a burst of requests is limited to
//! the rate at which the set can take changes, and none is lost silently.

use std::fs::File;
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;

/// How long a request waits for another operator's change at least: a change that needs the
/// design step takes up to about 2 s of a loaded machine's core.
pub const WAIT: Duration = Duration::from_secs(3);

/// The held lock; dropping the file releases it (as does the process ending, however it ends).
#[derive(Debug)]
pub(crate) struct ChangeLock {
    _file: File,
}

/// The lock file of `domain`'s live changes, in the temporary directory.
pub(crate) fn path(domain: &str) -> PathBuf {
    std::env::temp_dir().join(format!("pneuservo-{domain}.change.lock"))
}

/// The lock was held by another `pneuservo set` for the whole wait.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("rate limited: another `pneuservo set` was changing the set in domain `{domain}` for all of {waited_ms} ms (it holds {path}); nothing was published, try again")]
pub struct Busy {
    pub domain: String,
    pub waited_ms: u128,
    pub path: String,
}

impl ChangeLock {
    /// Takes the lock of `domain`, waiting up to `wait` for another holder to let go.
    pub(crate) fn acquire(domain: &str, wait: Duration) -> anyhow::Result<ChangeLock> {
        let path = path(domain);
        let file = open(&path)?;
        let started = Instant::now();
        // Waiters wake at different moments, so a crowd does not hit the lock in step; a thousand
        // of them poll 30 000 times a second at most.
        let poll = Duration::from_millis(20 + u64::from(std::process::id() % 32));
        loop {
            // SAFETY: flock on a descriptor this function owns; it only reads its arguments.
            if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
                return Ok(ChangeLock { _file: file });
            }
            let e = std::io::Error::last_os_error();
            if e.raw_os_error() != Some(libc::EWOULDBLOCK) {
                return Err(e).with_context(|| format!("cannot lock {}", path.display()));
            }
            if started.elapsed() >= wait {
                return Err(Busy { domain: domain.to_string(), waited_ms: started.elapsed().as_millis(), path: path.display().to_string() }.into());
            }
            std::thread::sleep(poll);
        }
    }
}

/// Opens the lock file, creating it if it is not there. An existing file is opened without
/// O_CREAT and read-only (flock needs no write access): in a sticky /tmp with
/// `fs.protected_regular` an O_CREAT open of another user's file fails even where its mode
/// would allow it, and two operators of one rig are two users.
fn open(path: &std::path::Path) -> anyhow::Result<File> {
    match File::open(path) {
        Ok(f) => Ok(f),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            use std::os::unix::fs::OpenOptionsExt;
            std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(false).mode(0o644).open(path).or_else(|_| File::open(path)).with_context(|| format!("cannot create the lock file {}", path.display()))
        }
        Err(e) => Err(e).with_context(|| format!("cannot open the lock file {}", path.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_waits_then_is_refused_naming_the_domain_and_a_released_lock_is_taken() {
        let domain = format!("lock-test-{}", std::process::id());
        let first = ChangeLock::acquire(&domain, Duration::ZERO).expect("free lock");
        let e = ChangeLock::acquire(&domain, Duration::from_millis(30)).expect_err("held");
        let busy = e.downcast_ref::<Busy>().expect("a Busy refusal");
        assert!(busy.waited_ms >= 30 && busy.domain == domain, "{busy:?}");
        assert!(e.to_string().contains("rate limited") && e.to_string().contains("nothing was published"), "{e}");
        let waiter = std::thread::spawn({
            let domain = domain.clone();
            move || ChangeLock::acquire(&domain, Duration::from_secs(5)).map(|_| ())
        });
        std::thread::sleep(Duration::from_millis(20));
        drop(first);
        waiter.join().expect("waiter").expect("taken once released");
        let _ = std::fs::remove_file(path(&domain));
    }
}
