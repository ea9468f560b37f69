//! The `[realtime]` section: how the clock master (plant simulator or DAQ bridge) asks the
//! kernel for real-time treatment. All off by default: on the reference 2-core VM SCHED_FIFO made
//! the loop slower (docs/design.md §6); on a rig PC with an isolated core they can help.

use serde::{Deserialize, Serialize};

use crate::config::validate::ParamError;

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RealtimeConfig {
    /// CPUs the clock master may run on (empty: any), e.g. [1] for a core given by isolcpus=1.
    pub cpu_affinity: Vec<u32>,
    /// SCHED_FIFO priority, 1 to 99 (0: the normal scheduler). Needs LimitRTPRIO or CAP_SYS_NICE.
    pub fifo_priority: u32,
    /// Lock all pages in memory (mlockall), so the loop never waits for a page-in. Needs LimitMEMLOCK.
    pub mlockall: bool,
}

/// `[realtime]` validated.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RealtimeSetup {
    pub cpu_affinity: Vec<u32>,
    /// None: the normal scheduler.
    pub fifo_priority: Option<u32>,
    pub mlockall: bool,
}

impl RealtimeSetup {
    pub fn new(c: &RealtimeConfig) -> Result<RealtimeSetup, ParamError> {
        if c.fifo_priority > 99 {
            return Err(ParamError::new("realtime.fifo_priority", c.fifo_priority, "must be 0 (off) or 1 to 99"));
        }
        if let Some(cpu) = c.cpu_affinity.iter().find(|c| **c >= 1024) {
            return Err(ParamError::new("realtime.cpu_affinity", cpu, "CPU numbers must be below 1024"));
        }
        Ok(RealtimeSetup { cpu_affinity: c.cpu_affinity.clone(), fifo_priority: (c.fifo_priority > 0).then_some(c.fifo_priority), mlockall: c.mlockall })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_by_default_and_bad_values_name_their_key() {
        assert_eq!(RealtimeSetup::new(&RealtimeConfig::default()).expect("valid"), RealtimeSetup::default());
        let e = RealtimeSetup::new(&RealtimeConfig { fifo_priority: 120, ..RealtimeConfig::default() }).expect_err("too high");
        assert_eq!(e.key, "realtime.fifo_priority");
    }
}
