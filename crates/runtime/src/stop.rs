//! The stop token every library loop is given, as mini-redis hands each connection its shutdown:
//! a loop stops when its token is set, whoever sets it (the process's signal handler, a test, the
//! thread that spawned it). No loop reads a process-wide flag, so several loops, each with its own
//! token, run side by side in one test process.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A shared "please stop" flag: clones see the same flag.
#[derive(Debug, Clone, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// A token nobody has set yet.
    pub fn new() -> Stop {
        Stop::default()
    }

    /// Asks every loop holding a clone of this token to stop. Only an atomic store, so a signal
    /// handler may call it.
    pub fn request(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    pub fn requested(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reaches_every_clone_and_no_other_token() {
        let stop = Stop::new();
        let clone = stop.clone();
        let other = Stop::new();
        assert!(!clone.requested());
        stop.request();
        assert!(clone.requested() && stop.requested());
        assert!(!other.requested());
    }
}
